# world/opendrive/: the OpenDRIVE format itself: a file read into its
# elements, reference lines sampled, a Town written out. Making a Town of a
# file is world/towns/ (it goes through the style builder).
add_library(dreamtown_opendrive opendrive.cpp opendrive_export.cpp)
target_link_libraries(dreamtown_opendrive PUBLIC dreamtown_world PRIVATE pugixml::pugixml)
target_compile_options(dreamtown_opendrive PRIVATE ${DT_WARNINGS})
