# libFuzzer targets: one per tests/fuzz/fuzz_<name>.cpp (each defines
# LLVMFuzzerTestOneInput). Configure with clang:
#   CXX=clang++ cmake -S . -B build-fuzz -DSYLVA_BUILD_FUZZERS=ON -DSYLVA_BUILD_TESTS=OFF
#   ninja -C build-fuzz fuzz_las && build-fuzz/tests/fuzz/fuzz_las -max_total_time=600 corpus/
# (Debian: clang and libclang-rt-14-dev.) Crash inputs found are kept as regression
# tests under tests/data/fuzz/ and replayed by the normal unit tests.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SYLVA_BUILD_FUZZERS needs clang (CXX=clang++)")
endif()
file(GLOB fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp")
foreach(src ${fuzz_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sylva::sylva)
  target_compile_options(${name} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# The BlocksExchange half of fuzz_blocks_exchange needs pugixml (the ba component);
# without it that fuzzer covers the COLMAP text reader only.
if(TARGET fuzz_blocks_exchange AND TARGET sylva::ba)
  target_link_libraries(fuzz_blocks_exchange PRIVATE sylva::ba)
endif()
