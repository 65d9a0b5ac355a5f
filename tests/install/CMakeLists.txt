# An outside project that embeds radray through its installed CMake package.
# Built by the test Install.ConsumerProjectBuildsAndRenders (tests/install/run.cmake).
cmake_minimum_required(VERSION 3.25)
project(radray_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(radray 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE radray::radray)
