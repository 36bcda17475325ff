# learning/config/: MILE's settings (torch-free): the trainer's, the CLI's and
# the config fuzzer's.
# configs/mile.yaml compiled in, so the presets need no source tree.
set(DT_MILE_YAML_FILE ${PROJECT_SOURCE_DIR}/configs/mile.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DT_MILE_YAML_FILE})
file(READ ${DT_MILE_YAML_FILE} DT_MILE_YAML)
if(DT_MILE_YAML MATCHES "\\)dt_mile_yaml\"")
  message(FATAL_ERROR "configs/mile.yaml must not contain the raw-string end )dt_mile_yaml\"")
endif()
configure_file(mile_config_yaml.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/mile_config_yaml.cpp @ONLY)

add_library(dreamtown_mile_config mile_config.cpp ${CMAKE_CURRENT_BINARY_DIR}/mile_config_yaml.cpp)
target_include_directories(dreamtown_mile_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dreamtown_mile_config PRIVATE yaml-cpp)
target_compile_options(dreamtown_mile_config PRIVATE ${DT_WARNINGS})
