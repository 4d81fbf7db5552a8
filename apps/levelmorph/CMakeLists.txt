file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(levelmorph ${app_srcs})
target_link_libraries(levelmorph PRIVATE lm_lua levelmorph_core CLI11::CLI11 nlohmann_json::nlohmann_json)
