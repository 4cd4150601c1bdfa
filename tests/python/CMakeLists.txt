# The Python client against the real server (Debian's /usr/bin/python3 with
# python3-grpcio, python3-protobuf, python3-optuna; unittest, no PyPI).
if(NOT TARGET laminate_python OR NOT TARGET laminate-server OR NOT TARGET laminate-worker)
  return()
endif()
add_test(NAME python_client_test
  COMMAND ${LAMINATE_PYTHON3} -m unittest -v test_client
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_client_test PROPERTIES
  TIMEOUT 300 LABELS "service;python"
  ENVIRONMENT "PYTHONPATH=${LAMINATE_PYTHON_OUT}:${PROJECT_SOURCE_DIR}/client/python:${PROJECT_SOURCE_DIR}/examples;LAMINATE_SERVER_PATH=$<TARGET_FILE:laminate-server>;LAMINATE_WORKER_PATH=$<TARGET_FILE:laminate-worker>")
