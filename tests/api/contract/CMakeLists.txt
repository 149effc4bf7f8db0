# The API's contract, in node (packages from web/package-lock.json; npm ci in web/ installs
# them): api.openapi_lint lints api/openapi.yaml with Redocly's recommended rules; api.contract
# holds the spec against the real ddrive-server, with an emulated robot. Each exits 77
# (skipped) when web/node_modules lacks what it needs.
find_program(DDRIVE_NODE NAMES node nodejs)
if(NOT DDRIVE_NODE)
  message(STATUS "node not found: the API's lint and contract tests are not registered")
  return()
endif()

add_test(NAME api.openapi_lint COMMAND ${DDRIVE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/lint.mjs)
set_tests_properties(api.openapi_lint PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS "api;lint")

if(TARGET ddrive-server AND TARGET ddrive-robot)
  add_test(NAME api.contract COMMAND ${DDRIVE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/run.mjs)
  set_tests_properties(api.contract PROPERTIES
    ENVIRONMENT "DDRIVE_SERVER_BIN=$<TARGET_FILE:ddrive-server>;DDRIVE_ROBOT_BIN=$<TARGET_FILE:ddrive-robot>"
    SKIP_RETURN_CODE 77
    TIMEOUT 300
    LABELS "api;contract")
endif()
