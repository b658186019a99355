# imulab serve (issue 7): the HTTP + WebSocket server (Boost.Beast,
# header-only from Debian's libboost-dev), the JSON stream (PROTOCOL.md),
# the live loop through src/runtime + src/processing, the replay player, and
# the emulated board's slow tumble. The page itself is web/src/serve.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
add_library(imulab_serve STATIC frame_queue.cpp server.cpp protocol.cpp stream.cpp replay_player.cpp motion.cpp)
target_link_libraries(imulab_serve
  PUBLIC imulab_core imulab_processing imulab_runtime imulab_sim Boost::headers Threads::Threads
  PRIVATE imulab_web_assets nlohmann_json::nlohmann_json)
