# A project outside the tree that uses an installed gimbal.
cmake_minimum_required(VERSION 3.25)
project(gimbal_consumer LANGUAGES CXX)
find_package(gimbal 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE gimbal::gimbal)
