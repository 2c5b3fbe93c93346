dkvins_module(core
  SOURCES lie.cpp config.cpp log.cpp diagnostics.cpp measurements.cpp stop_token.cpp atomic_file.cpp pose_manifold.cpp
          heap_tuning.cpp
  DEPS Eigen3::Eigen Ceres::ceres yaml-cpp spdlog::spdlog fmt::fmt Threads::Threads)
