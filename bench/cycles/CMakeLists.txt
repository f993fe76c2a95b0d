# The Cycles benchmark family (docs/benchmark-family.md). CI renders only the tiny room (cached by
# content under ~/.cache/iif/cycles, so a re-run is instant), checks that our loader reads it and
# its ground truth is sane, then runs the main graph on it unchanged (only --set scene=DIR), as a
# user would on a scene nobody tuned on. Exit 77 (no `blender`) is a skip.
if(IIF_BUILD_TESTS)
  add_test(NAME cycles_tiny_room
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/family.py build tiny --iif $<TARGET_FILE:iif>)
  set_tests_properties(cycles_tiny_room PROPERTIES LABELS "cycles" SKIP_RETURN_CODE 77 TIMEOUT 600
                       FIXTURES_SETUP cycles_tiny)
  add_test(NAME cycles_tiny_e2e
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tiny_e2e.sh $<TARGET_FILE:iif> ${CMAKE_SOURCE_DIR}/graphs/iif.json --quiet)
  set_tests_properties(cycles_tiny_e2e PROPERTIES LABELS "cycles" SKIP_RETURN_CODE 77 TIMEOUT 900
                       FIXTURES_REQUIRED cycles_tiny)
endif()
