// `millsound bed SCENE --from FILE --out FILE.data [--set k=v]...`: any bed millsound reads (a LAMMPS/LIGGGHTS
// data file or text dump, a millsound .vtp snapshot or .msbed bed), checked against the scene, written as a
// LAMMPS data file (atom_style sphere, %.17g) that LAMMPS' and LIGGGHTS' read_data read.
#include <cstdio>

#include "commands.hpp"
#include "millsound/drum/bed_io.hpp"

namespace millsound::cli {
namespace {

struct BedArgs {
  std::string scene, from, out;
  std::vector<std::string> sets;
};

int bed_command(const BedArgs& a) {
  const drum::Scene scene = drum::load_scene(a.scene, parse_overrides(a.sets));
  const drum::BedConversion c = drum::convert_bed(a.from, scene, a.out, "scene " + scene.name + ", bed from " + a.from);
  std::printf("%s: %zu balls from the %s %s (velocities %s, angular velocities %s), largest overlap %.3g %% of a radius\n",
              a.out.c_str(), c.balls, drum::bed_format_name(c.format), a.from.c_str(), c.has_velocities ? "yes" : "no (0)",
              c.has_angular_velocities ? "yes" : "no (0)", 100.0 * c.fit.max_overlap_ratio);
  return 0;
}

}  // namespace

void add_bed(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<BedArgs>(app, action, "bed", "Convert a bed (LAMMPS/LIGGGHTS data or dump, millsound .vtp or .msbed) into a LAMMPS data file for a scene", bed_command);
  cmd->add_option("scene", args->scene, "Scene file (TOML) the bed must fit")->required();
  cmd->add_option("--from", args->from, "Bed file to read")->required();
  cmd->add_option("--out,-o", args->out, "LAMMPS data file to write")->required()->check(output_file());
  cmd->add_option("--set", args->sets, "Override a scene key: section.key=value; repeatable");
}

}  // namespace millsound::cli
