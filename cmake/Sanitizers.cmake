# -DIMULAB_SANITIZE=address,undefined or =thread (issue 9): the whole project,
# tests included, built with the compiler's sanitizers. Every test of such a
# build gets one more ctest label, IMULAB_SANITIZE_LABEL ("asan" or "tsan"),
# so `ctest --test-dir build-d -L asan` runs the whole suite sanitized.
# ThreadSanitizer cannot be combined with AddressSanitizer (GCC and Clang
# manuals, -fsanitize=thread), hence a separate build for it.
set(IMULAB_SANITIZE "" CACHE STRING "Sanitizers: address,undefined | thread | empty for none")
set(IMULAB_SANITIZE_LABEL "")
set(IMULAB_SANITIZER_RUNTIME "")  # the shared runtime to preload before libimulab_preload.so
if(IMULAB_SANITIZE)
  string(REPLACE ";" "," _imulab_san "${IMULAB_SANITIZE}")
  set(IMULAB_SANITIZE_LIST ${_imulab_san})  # "address,undefined": for -fsanitize= of builds outside this one
  if(_imulab_san MATCHES "thread" AND _imulab_san MATCHES "address")
    message(FATAL_ERROR "IMULAB_SANITIZE: thread and address cannot be combined; use two build directories")
  endif()
  if(_imulab_san MATCHES "thread")
    set(IMULAB_SANITIZE_LABEL tsan)
  else()
    set(IMULAB_SANITIZE_LABEL asan)
  endif()
  # -fno-sanitize-recover: an UndefinedBehaviorSanitizer finding fails the
  # test instead of printing a line that nobody reads.
  # -O1 -g1 after the build type's -O2 -g: the optimisation the sanitizers'
  # manuals recommend (fast enough to run the suite, stacks still exact) and
  # line tables only, which compile and link markedly faster than full -g.
  add_compile_options(-fsanitize=${_imulab_san} -fno-omit-frame-pointer -fno-sanitize-recover=all -O1 -g1)
  add_link_options(-fsanitize=${_imulab_san})
  # The runtime as a shared library (GCC's default; Clang's static one could
  # not be loaded into an uninstrumented program): `imulab emulate` and the
  # i2c-tools tests put it first in LD_PRELOAD, before libimulab_preload.so,
  # since ld.so must load it before libc (src/preload/launcher.cpp).
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    message(FATAL_ERROR "IMULAB_SANITIZE needs GCC (its sanitizer runtimes are shared libraries); Clang is for IMULAB_FUZZ")
  endif()
  # (UndefinedBehaviorSanitizer alone has no such constraint.)
  set(_imulab_runtime "")
  if(_imulab_san MATCHES "thread")
    set(_imulab_runtime libtsan.so)
  elseif(_imulab_san MATCHES "address")
    set(_imulab_runtime libasan.so)
  endif()
  if(_imulab_runtime)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${_imulab_runtime}
                    OUTPUT_VARIABLE IMULAB_SANITIZER_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
    get_filename_component(IMULAB_SANITIZER_RUNTIME "${IMULAB_SANITIZER_RUNTIME}" REALPATH)
  endif()
  message(STATUS "imulab: sanitizers ${_imulab_san}, tests labelled ${IMULAB_SANITIZE_LABEL}")
endif()

# -DIMULAB_FUZZ=ON (Clang only, fuzz/README.md): every library instrumented
# for libFuzzer's coverage and checked by AddressSanitizer and
# UndefinedBehaviorSanitizer; the harnesses themselves link libFuzzer's main
# (-fsanitize=fuzzer, fuzz/CMakeLists.txt).
if(IMULAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "IMULAB_FUZZ needs Clang (libFuzzer): cmake -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DIMULAB_FUZZ=ON")
  endif()
  if(IMULAB_SANITIZE)
    message(FATAL_ERROR "IMULAB_FUZZ already builds with address,undefined; leave IMULAB_SANITIZE empty")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
