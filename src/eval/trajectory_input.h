// Reading a trajectory given on the command line (--est, --gt) with errors that say what is wrong
// with the argument: a folder, a missing file, a file with no poses (not a trajectory).
#pragma once
#include <string>

#include "core/trajectory.h"

namespace dkvins::eval {

// TUM or EuRoC csv (auto-detected). `what` names the argument in messages ("--gt").
// DataError: "--est out/run: is a folder, expected a trajectory file (TUM or EuRoC csv), e.g.
// out/run/trajectory.tum"; "--gt x.csv: not found"; "--est y.txt: no poses (not a trajectory file?)".
Trajectory ReadTrajectoryInput(const std::string& path, const std::string& what);

}  // namespace dkvins::eval
