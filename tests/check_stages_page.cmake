# The stages page in a real browser (issue 9): headless Chromium opens DIR/index.html,
# runs its script (which checks every <img> decoded), and must report every image shown,
# no script errors and no console messages; then takes a screenshot (DIR/screenshot.png).
# Without Chromium the test says so and CTest reports it skipped (SKIP_REGULAR_EXPRESSION).
#   cmake -DCHROMIUM=path -DDIR=folder -P check_stages_page.cmake
if(NOT CHROMIUM)
  message("SKIPPED: no chromium found (scripts/setup.sh installs Debian's chromium): the stages page was not opened in a browser")
  return()
endif()
file(GLOB pngs RELATIVE ${DIR} ${DIR}/*.png)
list(REMOVE_ITEM pngs screenshot.png)
list(LENGTH pngs n)
if(n LESS 5)
  message(FATAL_ERROR "${DIR}: only ${n} images; run crosshatch stages first")
endif()
set(profile ${DIR}/.chromium-profile)
file(REMOVE_RECURSE ${profile})
# --no-sandbox: CI runs as root; --virtual-time-budget lets the load handlers run.
set(flags --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run --user-data-dir=${profile}
    --enable-logging=stderr --v=0 --virtual-time-budget=10000)
execute_process(COMMAND ${CHROMIUM} ${flags} --dump-dom file://${DIR}/index.html
                OUTPUT_VARIABLE dom ERROR_VARIABLE log RESULT_VARIABLE rc TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "chromium --dump-dom failed (${rc}):\n${log}")
endif()
string(REGEX MATCH "<body data-images=\"([0-9]+) of ([0-9]+)\" data-errors=\"([0-9]+)\"" body "${dom}")
if(NOT body)
  message(FATAL_ERROR "the page's script did not run (no data-images on <body>):\n${log}")
endif()
set(shown ${CMAKE_MATCH_1})
set(total ${CMAKE_MATCH_2})
set(errors ${CMAKE_MATCH_3})
if(NOT shown EQUAL total OR NOT total EQUAL n OR NOT errors EQUAL 0)
  message(FATAL_ERROR "${shown} of ${total} images shown, ${n} images in the folder, ${errors} errors")
endif()
string(REGEX MATCHALL "[^\n]*:CONSOLE[^\n]*" console "${log}")
if(console)
  message(FATAL_ERROR "console messages:\n${console}")
endif()
execute_process(COMMAND ${CHROMIUM} ${flags} --hide-scrollbars --window-size=1100,3000 --screenshot=${DIR}/screenshot.png
                        file://${DIR}/index.html
                WORKING_DIRECTORY ${DIR} OUTPUT_QUIET ERROR_VARIABLE log RESULT_VARIABLE rc TIMEOUT 120)
file(SIZE ${DIR}/screenshot.png size)
if(NOT rc EQUAL 0 OR size LESS 20000)
  message(FATAL_ERROR "no screenshot (${rc}, ${size} bytes):\n${log}")
endif()
file(REMOVE_RECURSE ${profile})
message(STATUS "${DIR}/index.html: ${shown} of ${total} images shown, no errors; screenshot ${size} bytes")
