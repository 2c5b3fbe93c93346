// Seed for fuzz_vocabulary: trains a tiny vocabulary (k 3, 2 levels) on random 256-bit
// descriptors and saves it to argv[1].
#include <iostream>
#include <random>

#include "loop/vocabulary_io.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_vocabulary_seed OUT.voc\n";
    return 2;
  }
  std::mt19937_64 rng(7);
  std::vector<dkvins::loop::DescriptorSet> docs;
  for (int d = 0; d < 4; ++d) {
    dkvins::loop::DescriptorSet s(256, 30);
    for (auto& w : s.data()) w = rng();
    docs.push_back(s);
  }
  dkvins::loop::VocabularyOptions o;
  o.k = 3;
  o.levels = 2;
  o.descriptor_name = "seed";
  dkvins::loop::SaveVocabulary(dkvins::loop::Vocabulary::Train(docs, o), argv[1]);
  return 0;
}
