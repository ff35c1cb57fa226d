# Project-wide warning flags, applied per target through saccade_warnings().
add_library(saccade_warnings INTERFACE)
target_compile_options(saccade_warnings INTERFACE
  -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic -Wno-missing-field-initializers
  $<$<BOOL:${SACCADE_WERROR}>:-Werror>)
function(saccade_warnings target)
  target_link_libraries(${target} PRIVATE saccade_warnings)
endfunction()
