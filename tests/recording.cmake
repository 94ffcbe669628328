# MCAP files of `graspd run --mcap` read by the reference reader (@mcap/core) in node
# (tests/recording/*.test.mjs; the server's recordings and Foxglove are in tests/server, which
# use tests/recording/mcap_helpers.mjs). Install the packages first: npm ci --prefix
# tests/recording (scripts/test.sh does it).
if(GRASPD_NODE)
  add_test(NAME recording_node
           COMMAND ${GRASPD_NODE} --test --test-concurrency=1 ${CMAKE_CURRENT_SOURCE_DIR}/recording/)
  set_tests_properties(recording_node PROPERTIES
    ENVIRONMENT "GRASPD_BIN=$<TARGET_FILE:graspd>"
    TIMEOUT 400 RUN_SERIAL TRUE)
endif()

# The Python client (api/python) against a real graspd serve, with Debian's python3-websockets.
# Debian's interpreter first (python3-websockets is installed for it), then any on PATH.
find_program(GRASPD_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(GRASPD_PYTHON python3)
if(GRASPD_PYTHON)
  add_test(NAME python_client
           COMMAND ${GRASPD_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/api/python/graspd_client_test.py -v)
  set_tests_properties(python_client PROPERTIES ENVIRONMENT "GRASPD_BIN=$<TARGET_FILE:graspd>" TIMEOUT 300 RUN_SERIAL TRUE)
endif()
