// Where a glTF document's JSON references accessors and bufferViews from outside the
// animations (the places the writer renumbers): walkers over the original JSON, calling f on
// each index value found.
#pragma once
#include <initializer_list>
#include <nlohmann/json.hpp>

namespace rotclean::detail {

using nlohmann::json;

// The value at o[keys[0]][keys[1]]..., or null when some level is missing or not an object.
inline const json* find_path(const json& o, std::initializer_list<const char*> keys) {
  const json* p = &o;
  for (const char* k : keys) {
    if (!p->is_object()) return nullptr;
    auto it = p->find(k);
    if (it == p->end()) return nullptr;
    p = &*it;
  }
  return p;
}

inline json* find_path(json& o, std::initializer_list<const char*> keys) {
  return const_cast<json*>(find_path(static_cast<const json&>(o), keys));
}

// Calls f(json& index) for every accessor reference outside animations.
template <class F>
void for_each_accessor_ref(json& j, F&& f) {
  auto each_value = [&](json* obj) {
    if (obj && obj->is_object())
      for (auto& [k, v] : obj->items())
        if (v.is_number_integer()) f(v);
  };
  if (json* meshes = find_path(j, {"meshes"}); meshes && meshes->is_array())
    for (json& mesh : *meshes)
      if (json* prims = find_path(mesh, {"primitives"}); prims && prims->is_array())
        for (json& prim : *prims) {
          each_value(find_path(prim, {"attributes"}));
          if (json* idx = find_path(prim, {"indices"}); idx && idx->is_number_integer()) f(*idx);
          if (json* targets = find_path(prim, {"targets"}); targets && targets->is_array())
            for (json& t : *targets) each_value(&t);
        }
  if (json* skins = find_path(j, {"skins"}); skins && skins->is_array())
    for (json& skin : *skins)
      if (json* ibm = find_path(skin, {"inverseBindMatrices"}); ibm && ibm->is_number_integer())
        f(*ibm);
  if (json* nodes = find_path(j, {"nodes"}); nodes && nodes->is_array())
    for (json& node : *nodes)
      each_value(find_path(node, {"extensions", "EXT_mesh_gpu_instancing", "attributes"}));
}

// Calls f(json& index) for every bufferView reference outside accessors.
template <class F>
void for_each_view_ref_outside_accessors(json& j, F&& f) {
  if (json* images = find_path(j, {"images"}); images && images->is_array())
    for (json& image : *images)
      if (json* v = find_path(image, {"bufferView"}); v && v->is_number_integer()) f(*v);
  if (json* meshes = find_path(j, {"meshes"}); meshes && meshes->is_array())
    for (json& mesh : *meshes)
      if (json* prims = find_path(mesh, {"primitives"}); prims && prims->is_array())
        for (json& prim : *prims)
          if (json* v = find_path(prim, {"extensions", "KHR_draco_mesh_compression", "bufferView"});
              v && v->is_number_integer())
            f(*v);
}

template <class F>
void for_each_view_ref_of_accessor(json& a, F&& f) {
  if (json* v = find_path(a, {"bufferView"}); v && v->is_number_integer()) f(*v);
  if (json* v = find_path(a, {"sparse", "indices", "bufferView"}); v && v->is_number_integer())
    f(*v);
  if (json* v = find_path(a, {"sparse", "values", "bufferView"}); v && v->is_number_integer())
    f(*v);
}

}  // namespace rotclean::detail
