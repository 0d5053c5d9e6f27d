# A project outside hopnav that uses the installed package (tests/install/install_consumer.sh).
cmake_minimum_required(VERSION 3.20)
project(hopnav_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(hopnav REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hopnav::rl)
