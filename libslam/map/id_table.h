#pragma once
// Entities by integer id: held in an id-ordered std::map (iteration in id order, so runs repeat;
// nodes never move, so a pointer to an entity stays valid until it is erased) plus a table of
// those pointers indexed by id, so a lookup is one array read instead of a tree search.
//
// Why: tracking looks up every point of its local map several times per frame (projection,
// matching, pose optimisation, the visibility counts), ~10^4 lookups per frame. A std::map search
// walks ~log2(N) nodes scattered over the heap; on the 3000-frame route that walk was the largest
// single cost of the local-map search and grew with the map. Ids are handed out densely from 0
// (Map::add_point / add_keyframe), so the table holds one pointer per id ever given: 8 bytes per
// id, a few MB for a million points.
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include "core/error.h"

namespace sp {

template <class T>
class IdTable {
 public:
  using Id = std::int64_t;
  using Entries = std::map<Id, T>;

  T* find(Id id) const {
    return id >= 0 && static_cast<std::size_t>(id) < slots_.size() ? slots_[static_cast<std::size_t>(id)] : nullptr;
  }
  // Inserts `value` under `id`, or replaces the entity already there.
  T& put(Id id, T value) {
    if (id < 0) throw Error("IdTable: negative id " + std::to_string(id));
    T& slot = entries_[id];
    slot = std::move(value);
    if (static_cast<std::size_t>(id) >= slots_.size()) slots_.resize(static_cast<std::size_t>(id) + 1, nullptr);
    slots_[static_cast<std::size_t>(id)] = &slot;
    return slot;
  }
  void erase(Id id) {
    if (!find(id)) return;
    entries_.erase(id);
    slots_[static_cast<std::size_t>(id)] = nullptr;
  }
  void clear() {
    entries_.clear();
    slots_.clear();
  }

  const Entries& entries() const { return entries_; }
  // Iteration that may change the entities but not which ids are held.
  typename Entries::iterator begin() { return entries_.begin(); }
  typename Entries::iterator end() { return entries_.end(); }
  typename Entries::const_iterator begin() const { return entries_.begin(); }
  typename Entries::const_iterator end() const { return entries_.end(); }
  std::size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }

 private:
  Entries entries_;
  std::vector<T*> slots_;
};

}  // namespace sp
