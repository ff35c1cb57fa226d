saccade_add_test(test_verify SOURCES test_verifier.cpp test_image_decode.cpp test_geometry_check.cpp test_locator.cpp test_appearance.cpp
  LIBS saccade_verify opencv_imgcodecs opencv_imgproc opencv_core)
if(TARGET saccade_sim)  # the affine look on a plate the simulated world renders turned away
  saccade_add_test(test_affine_look SOURCES test_affine_look.cpp
    LIBS saccade_verify saccade_sim opencv_imgcodecs opencv_imgproc opencv_core)
endif()
