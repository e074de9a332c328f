# A downstream project using an installed dracostem through find_package.
cmake_minimum_required(VERSION 3.16)
project(dracostem_consumer C)
set(DRACOSTEM_REQUIRED_VERSION 0.1 CACHE STRING "version asked of find_package")
find_package(DracoStem ${DRACOSTEM_REQUIRED_VERSION} REQUIRED)
add_executable(consumer main.c)
set_target_properties(consumer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_link_libraries(consumer PRIVATE DracoStem::dracostem)
