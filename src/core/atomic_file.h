// Files written whole or not at all: the content goes to PATH.tmp, which is renamed onto PATH, so
// a crash, a full disk or a failed write never leaves a partial file under the final name. The one
// implementation every writer of outputs (trajectories, stats, maps, vocabularies, plots, PLY)
// uses.
#pragma once
#include <functional>
#include <ostream>
#include <string>

namespace dkvins {

// body writes the content (binary mode). DataError "PATH: cannot write: REASON", "PATH: write
// failed (disk full?)" or "PATH: cannot rename PATH.tmp into place: REASON"; PATH.tmp is removed
// on failure and PATH keeps its old content.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& body);
void WriteFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace dkvins
