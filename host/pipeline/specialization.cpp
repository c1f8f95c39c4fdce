// specialization.cpp: scene features -> OpenCL build options.
#include "pipeline/specialization.h"

#include "clraster_types.h"

namespace clr {

std::string general_program_options() {
    return "-DCLR_GENERAL -DCLR_TEXTURES -DCLR_USE_VERTEX_COLORS -DCLR_USE_EMISSIVE -DCLR_NORMAL_MAPS";
}

std::string program_options(const SceneFeatures& f, const RenderSettings& settings) {
    if (settings.general_kernels) return general_program_options();
    std::string o = "-DCLR_SHADING_MODE=" + std::to_string(shading_code(settings.shading));
    o += " -DCLR_SPECULAR=" + std::string(settings.specular ? "1" : "0");
    o += " -DCLR_LIGHT_COUNT=" + std::to_string(f.light_count);
    if (f.directional_lights_only) o += " -DCLR_DIRECTIONAL_LIGHTS_ONLY";
    if (f.textures) {
        o += " -DCLR_TEXTURES";
        uint32_t min_filter, mag_filter;
        filter_codes(settings, &min_filter, &mag_filter);
        if (min_filter != CLR_FILTER_FROM_SAMPLER)
            o += " -DCLR_FILTER_MIN=" + std::to_string(min_filter) +
                 " -DCLR_FILTER_MAG=" + std::to_string(mag_filter);
    }
    if (f.vertex_colors) o += " -DCLR_USE_VERTEX_COLORS";
    if (f.emissive) o += " -DCLR_USE_EMISSIVE";
    if (f.unlit) o += " -DCLR_UNLIT";
    if (f.blend) o += " -DCLR_BLEND";
    if (f.normal_maps) o += " -DCLR_NORMAL_MAPS";
    return o;
}

std::string vertex_program_options(const SceneFeatures& f) {
    std::string o;
    if (f.skinning) o += " -DCLR_SKINNING";
    if (f.morphing) o += " -DCLR_MORPHING";
    return o;
}

}  // namespace clr
