# Included at the end of YADE's project() (build_yade.sh passes it as CMAKE_PROJECT_INCLUDE): YADE's
# Python modules and its preprocessing library (Shop, SpherePack) compile at -O1 instead of -O3.
# They run while a scene is built, read or saved, never inside a step, and their compile is mostly
# the compiler's front end: -O1 takes about a quarter off it (docs/setup.md). Floating-point results
# are the same at either level (no fast-math, no FMA on x86-64's baseline), which the bitwise
# comparison of docs/setup.md checks on whole campaigns.
cmake_language(DEFER CALL _brake_shock_light_targets)

function(_brake_shock_light_targets)
  get_property(python_modules DIRECTORY "${CMAKE_SOURCE_DIR}/py" PROPERTY BUILDSYSTEM_TARGETS)
  foreach(target IN LISTS python_modules ITEMS pre_dem)
    if(TARGET ${target})
      # after CMAKE_CXX_FLAGS_RELEASE on the command line, so this -O wins
      set_property(TARGET ${target} APPEND PROPERTY COMPILE_OPTIONS -O1)
    endif()
  endforeach()
endfunction()
