# A project that uses an installed grainwave:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(grainwave_consumer LANGUAGES CXX)
find_package(grainwave 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE grainwave::grainwave)
