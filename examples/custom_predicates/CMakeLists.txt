# A third-party expert-predicate plugin, built only from the installed hilorl:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<hilorl prefix> && cmake --build build
#   hilorl --plugin build/nearer_predicates.so plugins
cmake_minimum_required(VERSION 3.25)
project(nearer_predicates LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(hilorl 0.1 REQUIRED)
hilorl_add_plugin(nearer_predicates SOURCES nearer.cpp)
