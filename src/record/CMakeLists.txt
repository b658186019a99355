# Recording format (FORMAT.md): writer, recovering reader, CSV and HDF5 export.
# Uses imulab_core (Result, time) and the sample type of src/devices/sample.hpp
# (header only); zlib for CRC-32, nlohmann-json for the header, HDF5 for export,
# fmt for the time-order check's messages.
find_package(ZLIB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(imulab_record STATIC
  recording.cpp codec.cpp writer.cpp rotating_writer.cpp reader.cpp export_csv.cpp export_hdf5.cpp
  time_order.cpp)
target_link_libraries(imulab_record
  PUBLIC imulab_core
  PRIVATE ZLIB::ZLIB HDF5::HDF5 nlohmann_json::nlohmann_json fmt::fmt)
