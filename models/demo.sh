#!/usr/bin/env bash
# Renders every scene in models/ and the comparison sheets into out/.
# Run from anywhere (it works from the repository root); needs bin/shadelab
# (`make all`). Prints one line per file written.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bin=bin/shadelab
if [ ! -x "$bin" ]; then
    echo "demo.sh: $bin not found; build it first with 'make all'" >&2
    exit 1
fi
mkdir -p out

# run OUT COMMAND INPUT [FLAG...]: `shadelab COMMAND INPUT -o OUT [FLAG...]`,
# then reports the file (shadelab's own progress output is dropped; its
# warnings and errors on stderr are kept).
run() {
    local out=$1 command=$2 input=$3
    shift 3
    "$bin" "$command" "$input" -o "$out" "$@" >/dev/null
    echo "wrote $out"
}

for scene in models/*.scn; do
    name=$(basename "$scene" .scn)
    case "$scene" in
        # The scenes of third-party models need ../shared beside the repository.
        models/suzanne.scn | models/bunny.scn | models/teapot.scn | models/spot.scn | \
        models/subsurface.scn | models/subsurface-milk.scn)
            if [ ! -d ../shared/models ]; then
                echo "skipped $scene: ../shared/models is absent"
                continue
            fi ;;
    esac
    run "out/$name.png" render "$scene"
done

# A lone OBJ: automatic camera and the default three-light rig.
if [ -f ../shared/models/bunny/stanford-bunny.obj ]; then
    run out/bunny-obj.png render ../shared/models/bunny/stanford-bunny.obj
else
    echo "skipped out/bunny-obj.png: ../shared/models/bunny/stanford-bunny.obj is absent"
fi

# A textured asset as downloaded: the spider's five JPEGs (Windows paths in its MTL), sRGB output.
if [ -f ../shared/models/spider/spider.obj ]; then
    run out/spider.png render ../shared/models/spider/spider.obj --srgb
fi
# Spot in every shading mode (textures modulate as GL_MODULATE in Gouraud and flat).
if [ -d ../shared/models/spot ]; then
    run out/spot-compare.png compare models/spot.scn --size 320x240
fi

# Comparison sheets: flat / Gouraud / Phong shading x Phong / Blinn-Phong reflection.
run out/coarse-sphere-compare.png compare models/coarse-sphere.scn --diff
run out/showcase-compare.png compare models/showcase.scn

# Sweeps of one knob: Fresnel models on the optics scene, light samples on the area-lit box.
run out/optics-fresnel.png compare models/optics.scn --fresnel all --size 400x300
run out/cornell-samples.png compare models/cornell-area.scn --light-samples 1,4,16,64 --size 240x240
# The subsurface models side by side (diffuse, dipole, burley, walk) on the milk Suzanne.
if [ -d ../shared/models/suzanne ]; then
    run out/subsurface-milk-models.png compare models/subsurface-milk.scn --subsurface all --size 240x180
fi
