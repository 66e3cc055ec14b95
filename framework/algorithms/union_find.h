// Disjoint sets (union-find) over dense indices 0..size()-1 with path compression and set sizes:
// the RGB-D segmenter's region forest and the pointmap associator's label merges. Which root
// survives a union is the caller's rule (Link), so each user keeps its own.
#pragma once

#include <cstddef>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "framework/core/check.h"

namespace ccgs::algorithms {

template <typename Index = std::int32_t>
class UnionFind {
 public:
  UnionFind() = default;
  explicit UnionFind(std::size_t count) { Grow(count); }

  std::size_t size() const { return parent_.size(); }

  // Makes indices up to count - 1 exist; new ones are singletons.
  void Grow(std::size_t count) {
    const std::size_t old = parent_.size();
    if (count <= old) return;
    parent_.resize(count);
    std::iota(parent_.begin() + static_cast<std::ptrdiff_t>(old), parent_.end(), static_cast<Index>(old));
    size_.resize(count, 1);
  }

  // The root of x's set. Compresses the path, so later finds are O(1); logically const.
  Index Find(Index x) const {
    Index root = x;
    while (parent_[root] != root) root = parent_[root];
    while (parent_[x] != root) {
      const Index next = parent_[x];
      parent_[x] = root;
      x = next;
    }
    return root;
  }

  // Joins the set rooted at `absorbed` into the one rooted at `survivor` (both must be roots).
  void Link(Index survivor, Index absorbed) {
    CCGS_CHECK(parent_[survivor] == survivor && parent_[absorbed] == absorbed,
               "UnionFind::Link: " << survivor << " and " << absorbed << " must both be roots");
    if (survivor == absorbed) return;
    parent_[absorbed] = survivor;
    size_[survivor] += size_[absorbed];
  }

  // Joins the sets of a and b, the larger set's root surviving (a's on a tie). Returns the root.
  Index UnionBySize(Index a, Index b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return a;
    if (size_[a] < size_[b]) std::swap(a, b);
    Link(a, b);
    return a;
  }

  // Number of elements in the set rooted at `root`.
  std::size_t SetSize(Index root) const { return size_[root]; }

 private:
  mutable std::vector<Index> parent_;
  std::vector<std::size_t> size_;
};

}  // namespace ccgs::algorithms
