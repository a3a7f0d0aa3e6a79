# Options private to sylva's own tests, tools, examples and benchmarks (never set on
# the INTERFACE target a consumer links).
function(sylva_private_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(SYLVA_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                           -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()
