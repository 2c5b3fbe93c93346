# rosbag/: ROS bag 2.0 reader (chunks: none, bz2 via libbz2, lz4 frames via liblz4).
# rosbag2/: rosbag2 sqlite3 storage (libsqlite3) with CDR messages.
# png_grey: 8-bit grey PNGs inflated by libdeflate.
file(GLOB io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/rosbag/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/rosbag2/*.cpp)
find_package(BZip2 REQUIRED)
find_package(SQLite3 REQUIRED)
find_path(LZ4_INCLUDE_DIR lz4frame.h REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)
dkvins_module(io SOURCES ${io_sources}
              DEPS dkvins_core dkvins_camera opencv_core opencv_imgcodecs opencv_imgproc BZip2::BZip2 ${LZ4_LIBRARY} SQLite::SQLite3 PkgConfig::LIBDEFLATE
                   nlohmann_json::nlohmann_json)
target_include_directories(dkvins_io PRIVATE ${LZ4_INCLUDE_DIR})
