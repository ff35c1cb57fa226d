bands: [[200, 255], [150, 200], [100, 150], [50, 100]]
min_region_px: 256
max_candidates: 5
