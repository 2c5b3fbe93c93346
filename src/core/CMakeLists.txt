dkvins_module(core
  SOURCES lie.cpp config.cpp log.cpp diagnostics.cpp measurements.cpp stop_token.cpp atomic_file.cpp
  DEPS Eigen3::Eigen yaml-cpp spdlog::spdlog fmt::fmt Threads::Threads)
