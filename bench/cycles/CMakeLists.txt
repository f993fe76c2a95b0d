# The Cycles benchmark family (docs/benchmark-family.md). CI renders only the tiny room (cached by
# content under ~/.cache/iif/cycles, so a re-run is instant) and checks that our loader reads it
# and its ground truth is sane; exit 77 (no `blender`) is a skip.
if(IIF_BUILD_TESTS)
  add_test(NAME cycles_tiny_room
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/family.py build tiny --iif $<TARGET_FILE:iif>)
  set_tests_properties(cycles_tiny_room PROPERTIES LABELS "cycles" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
