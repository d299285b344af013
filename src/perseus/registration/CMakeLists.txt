# Registration (layer 6): placing maps and trajectories in another frame.
# Add sources to REGISTRATION_SRCS and tests below as the module grows.
set(REGISTRATION_SRCS
  point_index.cc
  icp.cc
  hand_eye.cc
  board_poses.cc
  trajectory_alignment.cc
  scale_drift.cc
  registration_picture.cc
)
perseus_module(NAME registration
  SRCS ${REGISTRATION_SRCS}
  DEPS perseus::io perseus::camera perseus::geometry Eigen3::Eigen
  PRIVATE_DEPS perseus_nanoflann TBB::tbb opencv_imgcodecs opencv_imgproc)

perseus_test(NAME icp SRCS icp_test.cc point_index_test.cc DEPS perseus::registration)
perseus_test(NAME alignment SRCS hand_eye_test.cc trajectory_alignment_test.cc scale_drift_test.cc
  registration_picture_test.cc
  DEPS perseus::registration opencv_calib3d)
# Hand-eye on the simulator's calibration sequence (checkerboard views + robot log; a test-only
# dependency on sim, defined later).
perseus_test(NAME hand_eye_sim SRCS hand_eye_sim_test.cc DEPS perseus::registration perseus::sim)

# `perseus handeye --checkerboard` on a simulated calibration sequence, and its input errors.
if(PERSEUS_BUILD_TESTS)
  set(he_data ${PROJECT_BINARY_DIR}/test_output/cli_handeye)
  add_test(NAME cli_handeye_dataset
    COMMAND perseus simulate --frames 2 --mesh-spacing 1.0 --calib-images 14 --seed 3
            --overwrite --out ${he_data})
  set_tests_properties(cli_handeye_dataset PROPERTIES FIXTURES_SETUP handeye_data)
  add_test(NAME cli_handeye_checkerboard
    COMMAND perseus handeye --robot ${he_data}/calib/robot.csv --checkerboard ${he_data}/calib
            --camera ${he_data}/camera.yaml --out ${he_data}/../cli_handeye.yaml)
  set_tests_properties(cli_handeye_checkerboard PROPERTIES FIXTURES_REQUIRED handeye_data
    PASS_REGULAR_EXPRESSION "hand-eye \\(AX = XB, Park–Martin\\) from [0-9]+ synchronised poses")
  add_test(NAME cli_handeye_needs_one_pose_source_fails
    COMMAND perseus handeye --robot ${he_data}/calib/robot.csv)
  set_tests_properties(cli_handeye_needs_one_pose_source_fails PROPERTIES
    FIXTURES_REQUIRED handeye_data
    PASS_REGULAR_EXPRESSION "error: handeye: give the camera poses either as --poses TUM or as")
  add_test(NAME cli_handeye_checkerboard_needs_camera_fails
    COMMAND perseus handeye --robot ${he_data}/calib/robot.csv --checkerboard ${he_data}/calib)
  set_tests_properties(cli_handeye_checkerboard_needs_camera_fails PROPERTIES
    FIXTURES_REQUIRED handeye_data
    PASS_REGULAR_EXPRESSION "error: --camera: required with --checkerboard")
endif()
