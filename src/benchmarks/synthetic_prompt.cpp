#include "benchmarks/synthetic_prompt.h"

#include "common/error.h"
#include "common/rng.h"

namespace sgdrive {

std::vector<int64_t> synthetic_prompt(int frames, int64_t image_tokens, const QueryCounts& queries,
                                      int text_tokens, const PromptIds& special, uint64_t seed) {
  const int delimiters = 2 * frames + 2 + (queries.dream_world ? 2 : 0), header = 5;
  require(text_tokens > delimiters + header, "--text-tokens {}: needs more than the {} delimiter and header tokens",
          text_tokens, delimiters + header);
  Rng rng(seed);
  std::vector<int64_t> ids;
  auto text = [&](int n) {
    for (int i = 0; i < n; ++i) ids.push_back(rng.integer(0, special.text_end - 1));
  };
  auto block = [&](int64_t id, int64_t n) {  // a delimiter, n × id, a delimiter
    text(1);
    ids.insert(ids.end(), size_t(n), id);
    text(1);
  };
  text(text_tokens - delimiters - header);
  for (int f = 0; f < frames; ++f) block(special.image_context, image_tokens);
  block(special.world, queries.world_tokens());
  if (queries.dream_world) block(special.dream, queries.dream_tokens());
  text(header);
  return ids;
}

}  // namespace sgdrive
