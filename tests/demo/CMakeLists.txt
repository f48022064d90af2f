# The main job end to end, thin and fast: procman starts the whole constellation in a
# private network and the simulated Atlas walks the flat course by continuous re-planning.
# Serial, so the re-plan deadlines are not fought over by other tests.
add_test(NAME test_demo_walks_flat_course
  COMMAND "${CMAKE_SOURCE_DIR}/scripts/demo" --terrain "${CMAKE_SOURCE_DIR}/config/terrain/flat.yaml"
          --step-time 1.6 --timeout 240)
set_tests_properties(test_demo_walks_flat_course PROPERTIES
  TIMEOUT 420 RUN_SERIAL TRUE LABELS "e2e"
  ENVIRONMENT "FOOTHOLD_BIN=${CMAKE_BINARY_DIR}/bin;FOOTHOLD_CONFIG=${CMAKE_SOURCE_DIR}/config")

# Stairs (15-20 cm rises on 30 cm treads, up to a landing and down again) at the thesis'
# 4 s steps: the same constellation under procman, perception and planning all live.
# Labelled "long" (about 4-5 minutes), so ./foothold test leaves it out unless
# FOOTHOLD_TEST_LONG=1; ./foothold bench runs it.
add_test(NAME test_demo_walks_stairs
  COMMAND "${CMAKE_SOURCE_DIR}/scripts/demo" --terrain "${CMAKE_SOURCE_DIR}/config/terrain/stairs.yaml"
          --timeout 300)
set_tests_properties(test_demo_walks_stairs PROPERTIES
  TIMEOUT 480 RUN_SERIAL TRUE LABELS "e2e;long"
  ENVIRONMENT "FOOTHOLD_BIN=${CMAKE_BINARY_DIR}/bin;FOOTHOLD_CONFIG=${CMAKE_SOURCE_DIR}/config")

# The main job's default course (DRC-finals-like pallets: a 10° ramp, the peak's two halves
# rolled ±8°, a flat top, a 15° ramp down) at 4 s steps: about 5 minutes, labelled "long".
add_test(NAME test_demo_walks_drc_course
  COMMAND "${CMAKE_SOURCE_DIR}/scripts/demo" --timeout 600)
set_tests_properties(test_demo_walks_drc_course PROPERTIES
  TIMEOUT 840 RUN_SERIAL TRUE LABELS "e2e;long"
  ENVIRONMENT "FOOTHOLD_BIN=${CMAKE_BINARY_DIR}/bin;FOOTHOLD_CONFIG=${CMAKE_SOURCE_DIR}/config")

# The thesis' lab course (14 rows of cinder blocks: stacks of 1-3, tops tilted 15° in pitch
# and roll, cracks between blocks) at 4 s steps: about 3-4 minutes, labelled "long".
add_test(NAME test_demo_walks_lab_course
  COMMAND "${CMAKE_SOURCE_DIR}/scripts/demo" --terrain "${CMAKE_SOURCE_DIR}/config/terrain/thesis_lab_course.yaml"
          --timeout 600)
set_tests_properties(test_demo_walks_lab_course PROPERTIES
  TIMEOUT 840 RUN_SERIAL TRUE LABELS "e2e;long"
  ENVIRONMENT "FOOTHOLD_BIN=${CMAKE_BINARY_DIR}/bin;FOOTHOLD_CONFIG=${CMAKE_SOURCE_DIR}/config")
