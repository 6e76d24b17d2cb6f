# A project outside the tree that uses an installed forcecap through find_package.
cmake_minimum_required(VERSION 3.25)
project(forcecap_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(forcecap REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE forcecap::sim forcecap::recon)
