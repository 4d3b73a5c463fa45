// mtl_maps.hpp — the texture map statements of an MTL file (map_Kd, bump,
// norm, ...): which material slot each fills, how its file name is
// resolved, and the texture it names, decoded once per load.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "shadelab/mesh.hpp"
#include "shadelab/texture.hpp"

namespace shadelab {

// The map statements shadelab reads, in Material's order.
enum class MapSlot { ka, kd, ks, ns, d, ke, bump, norm };
inline constexpr int map_slot_count = 8;

// The slot an MTL keyword fills (map_Ka, map_Kd, map_Ks, map_Ns, map_d,
// map_Ke, bump / map_bump / map_Bump, norm), or none.
std::optional<MapSlot> map_slot_of(std::string_view keyword);
std::string_view keyword_of(MapSlot slot);  // for messages
TextureMap& map_of(Material& material, MapSlot slot);

// Colour maps (Ka, Kd, Ks, Ke) hold sRGB-encoded numbers, data maps
// (Ns, d, bump, norm) linear ones.
TexelEncoding encoding_of(MapSlot slot);

// The image a map statement names, relative to the folder of the MTL
// file: blanks around the name dropped, `\` taken as a folder separator
// (files written on Windows), spaces inside the name kept.
std::string resolve_map_path(const std::string& mtl_path, std::string_view name);

// One map statement as tinyobjloader parsed it, with where it was.
struct MapStatement {
    MapSlot slot;
    std::string name;     // the file name as written
    TextureMap options;   // offset, scale, clamp, bump multiplier (texture unset)
    std::string mtl_path;
    int line = 0;         // 0 when unknown
};

// Textures decoded during one load, each file once per encoding, and the
// files that failed (each reported once).
class TextureCache {
public:
    // The index in `textures` of the image at `path`, decoded as
    // `encoding` (decoding it on first use), or -1 with `why` set.
    int index_of(const std::string& path, TexelEncoding encoding, std::vector<SharedTexture>& textures,
                 std::string* why);

private:
    std::map<std::pair<std::string, TexelEncoding>, int> index_;
    std::map<std::pair<std::string, TexelEncoding>, std::string> failed_;
};

// Binds the texture of `statement` to its slot of `material`. A missing
// or unreadable image is a warning naming the MTL file and line; the
// material then keeps its constant value for that slot.
void attach_map(Material& material, const MapStatement& statement, TextureCache& cache,
                std::vector<SharedTexture>& textures, std::vector<std::string>* warnings);

}  // namespace shadelab
