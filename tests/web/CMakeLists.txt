# Browser tests of the dashboard (web/): node's test runner drives Debian's chromium through
# playwright-core against the real ddrive-server. Skipped (exit 77) when web/node_modules is
# missing (npm ci in web/ installs it) or chromium is not installed.
if(TARGET ddrive-server)
  find_program(DDRIVE_NODE NAMES node nodejs)
  if(DDRIVE_NODE)
    add_test(NAME web.dashboard
             COMMAND ${DDRIVE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/run.mjs
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
    set(DDRIVE_WEB_ENV "DDRIVE_SERVER_BIN=$<TARGET_FILE:ddrive-server>")
    # The robots view's tests start emulated robots (ddrive-robot).
    if(TARGET ddrive-robot)
      list(APPEND DDRIVE_WEB_ENV "DDRIVE_ROBOT_BIN=$<TARGET_FILE:ddrive-robot>")
    endif()
    set_tests_properties(web.dashboard PROPERTIES
      ENVIRONMENT "${DDRIVE_WEB_ENV}"
      SKIP_RETURN_CODE 77
      TIMEOUT 900
      LABELS "web;browser"
      RUN_SERIAL TRUE)
  else()
    message(STATUS "node not found: the dashboard's browser tests are not registered")
  endif()
endif()
