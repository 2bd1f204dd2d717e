# The one warning set for the whole tree.
function(gimbal_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(GIMBAL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
