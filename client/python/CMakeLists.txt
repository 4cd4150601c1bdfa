# The Python client: Protobuf and gRPC modules generated from the protos at
# build time (protoc --python_out, grpc_python_plugin from
# protobuf-compiler-grpc) into ${CMAKE_BINARY_DIR}/python, for Debian's own
# interpreter (python3-grpcio, python3-protobuf; never PyPI). Use it with
#   PYTHONPATH=build/python:client/python /usr/bin/python3 ...
# Left out (with a message) when the plugin or the Debian modules are missing.
find_program(LAMINATE_GRPC_PYTHON_PLUGIN grpc_python_plugin)
# Debian's interpreter, which may not be the first python3 on PATH.
find_program(LAMINATE_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(LAMINATE_PYTHON_OK FALSE)
if(LAMINATE_GRPC_PYTHON_PLUGIN AND LAMINATE_PYTHON3)
  execute_process(COMMAND ${LAMINATE_PYTHON3} -c "import grpc, google.protobuf"
                  RESULT_VARIABLE laminate_py_rc OUTPUT_QUIET ERROR_QUIET)
  if(laminate_py_rc EQUAL 0)
    set(LAMINATE_PYTHON_OK TRUE)
  endif()
endif()
if(NOT LAMINATE_PYTHON_OK)
  message(STATUS "Python client: left out (needs grpc_python_plugin and python3-grpcio, "
                 "python3-protobuf for /usr/bin/python3: scripts/install-deps.sh)")
  return()
endif()

set(LAMINATE_PYTHON_OUT ${CMAKE_BINARY_DIR}/python)
set(LAMINATE_PYTHON_OUT ${LAMINATE_PYTHON_OUT} PARENT_SCOPE)
set(LAMINATE_PYTHON3 ${LAMINATE_PYTHON3} PARENT_SCOPE)
file(GLOB laminate_py_protos ${PROJECT_SOURCE_DIR}/proto/laminate/v1/*.proto)
set(laminate_py_outputs)
foreach(proto ${laminate_py_protos})
  get_filename_component(stem ${proto} NAME_WE)
  list(APPEND laminate_py_outputs
       ${LAMINATE_PYTHON_OUT}/laminate/v1/${stem}_pb2.py
       ${LAMINATE_PYTHON_OUT}/laminate/v1/${stem}_pb2_grpc.py)
endforeach()
add_custom_command(
  OUTPUT ${laminate_py_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LAMINATE_PYTHON_OUT}
  COMMAND protobuf::protoc -I ${PROJECT_SOURCE_DIR}/proto
          --python_out=${LAMINATE_PYTHON_OUT} --grpc_python_out=${LAMINATE_PYTHON_OUT}
          --plugin=protoc-gen-grpc_python=${LAMINATE_GRPC_PYTHON_PLUGIN}
          ${laminate_py_protos}
  COMMAND ${CMAKE_COMMAND} -E touch ${LAMINATE_PYTHON_OUT}/laminate/__init__.py
  COMMAND ${CMAKE_COMMAND} -E touch ${LAMINATE_PYTHON_OUT}/laminate/v1/__init__.py
  DEPENDS ${laminate_py_protos}
  COMMENT "Python modules from the protos (protoc + grpc_python_plugin)")
add_custom_target(laminate_python ALL DEPENDS ${laminate_py_outputs})
