// render_scene: renders a glTF scene with the installed clraster library and writes the image
// as a PAM file (RGBA, 8-bit sRGB), plus how many pixels the scene covers.
//   render_scene SCENE OUT.pam [WIDTH HEIGHT [DEVICE]]
#include <clraster/clraster.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
    if (argc < 3) {
        std::cerr << "usage: render_scene SCENE OUT.pam [WIDTH HEIGHT [DEVICE]]\n";
        return 2;
    }
    try {
        clraster::Scene scene = clraster::Scene::load(argv[1]);
        clraster::Renderer renderer(argc > 5 ? argv[5] : "");

        clraster::RenderOptions options;
        options.settings.set("width", argc > 3 ? argv[3] : "320").set("height", argc > 4 ? argv[4] : "240");
        options.passes = {clraster::Pass::Triangle};
        clraster::Image image = renderer.render(scene, options);

        size_t covered = 0;
        for (uint32_t id : image.triangle) covered += id != clraster::kNoId;

        std::ofstream out(argv[2], std::ios::binary);
        out << "P7\nWIDTH " << image.width << "\nHEIGHT " << image.height
            << "\nDEPTH 4\nMAXVAL 255\nTUPLTYPE RGB_ALPHA\nENDHDR\n";
        out.write(reinterpret_cast<const char*>(image.rgba8.data()), std::streamsize(image.rgba8.size()));
        if (!out) throw clraster::Error(std::string(argv[2]) + ": cannot write");

        std::cout << scene.source() << ": " << image.width << "x" << image.height << ", "
                  << scene.triangle_count() << " triangles, " << covered << " pixels covered, on "
                  << renderer.device().label << "\n";
        return 0;
    } catch (const clraster::Error& e) {
        std::cerr << "render_scene: " << e.what() << "\n";
        return 1;
    }
}
