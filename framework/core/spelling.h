// "Did you mean …?" for a misspelt key or id: the closest of the known words, when it is close.
#pragma once

#include <string>
#include <vector>

namespace ccgs::core {

// The candidate nearest to `word` by edit distance (insertions, deletions, substitutions and
// swaps of neighbours), when at most a third of the word (and at least one edit) separates them;
// "" otherwise, or when `word` is itself a candidate.
std::string ClosestMatch(const std::string& word, const std::vector<std::string>& candidates);

// "; did you mean 'x'?" for ClosestMatch's answer, "" when there is none.
std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace ccgs::core
