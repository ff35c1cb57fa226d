bands: [[255, 200]]
min_region_px: -3
