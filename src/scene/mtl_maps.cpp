// mtl_maps.cpp — texture map statements to material slots (mtl_maps.hpp).
#include "scene/mtl_maps.hpp"

#include <algorithm>
#include <filesystem>

#include "scene/texture_load.hpp"
#include "shadelab/error.hpp"

namespace shadelab {

namespace {

struct MapKeyword {
    std::string_view word;
    MapSlot slot;
};
// tinyobjloader's keywords for the maps it parses (map_bump and map_Bump
// are its spellings of bump).
constexpr MapKeyword map_keywords[] = {
    {"map_Ka", MapSlot::ka}, {"map_Kd", MapSlot::kd}, {"map_Ks", MapSlot::ks},     {"map_Ns", MapSlot::ns},
    {"map_d", MapSlot::d},   {"map_Ke", MapSlot::ke}, {"bump", MapSlot::bump},     {"map_bump", MapSlot::bump},
    {"map_Bump", MapSlot::bump}, {"norm", MapSlot::norm},
};

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

}  // namespace

std::optional<MapSlot> map_slot_of(std::string_view keyword) {
    for (const MapKeyword& k : map_keywords)
        if (k.word == keyword) return k.slot;
    return std::nullopt;
}

std::string_view keyword_of(MapSlot slot) {
    for (const MapKeyword& k : map_keywords)
        if (k.slot == slot) return k.word;
    return "map";
}

TextureMap& map_of(Material& m, MapSlot slot) {
    switch (slot) {
        case MapSlot::ka: return m.map_ka;
        case MapSlot::kd: return m.map_kd;
        case MapSlot::ks: return m.map_ks;
        case MapSlot::ns: return m.map_ns;
        case MapSlot::d: return m.map_d;
        case MapSlot::ke: return m.map_ke;
        case MapSlot::bump: return m.bump;
        case MapSlot::norm: break;
    }
    return m.norm;
}

TexelEncoding encoding_of(MapSlot slot) {
    const bool colour = slot == MapSlot::ka || slot == MapSlot::kd || slot == MapSlot::ks || slot == MapSlot::ke;
    return colour ? TexelEncoding::srgb : TexelEncoding::linear;
}

std::string resolve_map_path(const std::string& mtl_path, std::string_view name) {
    while (!name.empty() && is_blank(name.front())) name.remove_prefix(1);
    while (!name.empty() && is_blank(name.back())) name.remove_suffix(1);
    std::string file(name);
    std::replace(file.begin(), file.end(), '\\', '/');
    const std::filesystem::path rel(file);
    if (rel.is_absolute()) return rel.lexically_normal().string();
    return (std::filesystem::path(mtl_path).parent_path() / rel).lexically_normal().string();
}

int TextureCache::index_of(const std::string& path, TexelEncoding encoding, std::vector<SharedTexture>& textures,
                           std::string* why) {
    const auto key = std::make_pair(path, encoding);
    if (const auto it = index_.find(key); it != index_.end()) return it->second;
    if (const auto it = failed_.find(key); it != failed_.end()) {
        *why = it->second;
        return -1;
    }
    SharedTexture texture = load_texture(path, encoding, why);
    if (!texture) {
        failed_.emplace(key, *why);
        return -1;
    }
    textures.push_back(std::move(texture));
    const int index = static_cast<int>(textures.size()) - 1;
    index_.emplace(key, index);
    return index;
}

void attach_map(Material& material, const MapStatement& st, TextureCache& cache, std::vector<SharedTexture>& textures,
                std::vector<std::string>* warnings) {
    const std::string path = resolve_map_path(st.mtl_path, st.name);
    std::string why;
    const int index = st.name.empty() ? -1 : cache.index_of(path, encoding_of(st.slot), textures, &why);
    if (index < 0) {
        if (warnings)
            warnings->push_back(printable(InputError::format(
                st.mtl_path, st.line,
                "material '" + material.name + "': " + std::string(keyword_of(st.slot)) + " '" + path + "' " +
                    (st.name.empty() ? "names no file" : why) + "; using the constant value")));
        return;
    }
    TextureMap& map = map_of(material, st.slot);
    map = st.options;
    map.texture = index;
}

}  // namespace shadelab
