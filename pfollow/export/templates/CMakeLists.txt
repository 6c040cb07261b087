# ${NAME}: the controller as a library; add_subdirectory() this folder from your project
# and link the target ${NAME}.
cmake_minimum_required(VERSION 3.10)
project(${NAME} C)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)  # -std=c99, not gnu99: the code is plain C99
add_library(${NAME} ${NAME}.c)
target_include_directories(${NAME} PUBLIC $${CMAKE_CURRENT_SOURCE_DIR})
find_library(M_LIBRARY m)
if(M_LIBRARY)
  target_link_libraries(${NAME} PUBLIC $${M_LIBRARY})
endif()
add_executable(${NAME}_bench bench.c)
target_link_libraries(${NAME}_bench ${NAME})
