# Sanitizer builds: SACCADE_SANITIZE=address,undefined or thread (see CMakePresets.json).
if(SACCADE_SANITIZE)
  add_compile_options(-fsanitize=${SACCADE_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${SACCADE_SANITIZE})
  if(SACCADE_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()
