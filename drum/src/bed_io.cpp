// Bed files at the edge: readers of LAMMPS/LIGGGHTS data files and text dumps, millsound VTK snapshots and
// native beds; writers of LAMMPS data files and native beds. Every message is "file:line: what; how to fix".
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

#include <nlohmann/json.hpp>

#include "adapters.hpp"
#include "bed_engine.hpp"
#include "checkpoint.hpp"
#include "millsound/drum/bed_io.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/version.hpp"

namespace millsound::drum {

const char* bed_format_name(BedFormat f) {
  switch (f) {
    case BedFormat::lammps_data: return "LAMMPS data file";
    case BedFormat::lammps_dump: return "LAMMPS dump";
    case BedFormat::vtp: return "millsound VTK snapshot";
    case BedFormat::native: return "millsound bed";
  }
  return "?";
}

namespace {

constexpr std::string_view kNativeMagic = "millsound-bed 1\n";

[[noreturn]] void bad(const std::string& file, std::size_t line, const std::string& what) {
  throw SceneError(file + (line ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

struct Line {
  std::size_t number;
  std::string_view text;
};

std::vector<Line> split_lines(std::string_view text) {
  std::vector<Line> out;
  std::size_t start = 0, number = 1;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(start, end - start);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    out.push_back({number++, l});
    if (end == text.size()) break;
    start = end + 1;
  }
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t b = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
  return out;
}

/// The text before a '#' (trimmed) and the comment after it (trimmed).
std::pair<std::string_view, std::string_view> split_comment(std::string_view s) {
  const std::size_t h = s.find('#');
  if (h == std::string_view::npos) return {trim(s), {}};
  return {trim(s.substr(0, h)), trim(s.substr(h + 1))};
}

bool to_double(std::string_view t, double& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  return ec == std::errc() && end == t.data() + t.size() && std::isfinite(v);
}

bool to_u64(std::string_view t, std::uint64_t& v) {
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  return ec == std::errc() && end == t.data() + t.size();
}

bool to_i64(std::string_view t, std::int64_t& v) {
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  return ec == std::errc() && end == t.data() + t.size();
}

std::string quoted(std::string_view s) {
  std::string q(s.substr(0, 80));
  return "'" + q + (s.size() > 80 ? "…'" : "'");
}

double number(const std::string& file, const Line& l, std::string_view t, const char* what) {
  double v;
  if (!to_double(t, v))
    bad(file, l.number, std::string(what) + " " + quoted(t) + " is not a finite number (line " + quoted(l.text) + "); fix or remove the line");
  return v;
}

std::uint64_t atom_id(const std::string& file, const Line& l, std::string_view t) {
  std::uint64_t v;
  if (!to_u64(t, v) || v == 0)
    bad(file, l.number, "atom id " + quoted(t) + " is not a positive integer (line " + quoted(l.text) + ")");
  return v;
}

/// Sorts the balls by id; a repeated id is an error naming both lines.
void sort_by_id(Bed& bed) {
  std::stable_sort(bed.balls.begin(), bed.balls.end(), [](const BedBall& a, const BedBall& b) { return a.id < b.id; });
  for (std::size_t k = 1; k < bed.balls.size(); ++k)
    if (bed.balls[k].id == bed.balls[k - 1].id)
      bad(bed.source, bed.balls[k].line, "atom id " + std::to_string(bed.balls[k].id) + " appears twice (also line " +
                                             std::to_string(bed.balls[k - 1].line) + "); every ball needs its own id");
}

// ---- LAMMPS / LIGGGHTS data file ----------------------------------------------------------------------

const std::set<std::string, std::less<>> kDataSections = {
    "Atoms", "Velocities", "Masses", "Ellipsoids", "Lines", "Triangles", "Bodies", "Bonds", "Angles", "Dihedrals",
    "Impropers", "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs", "Angle Coeffs", "Dihedral Coeffs", "Improper Coeffs"};

/// Header keywords besides atoms / atom types / box: allowed when their count is 0 (a bed has only spheres).
const std::set<std::string, std::less<>> kZeroHeaderKeywords = {
    "bonds", "angles", "dihedrals", "impropers", "bond types", "angle types", "dihedral types", "improper types",
    "ellipsoids", "lines", "triangles", "bodies", "extra bond per atom", "extra angle per atom",
    "extra dihedral per atom", "extra improper per atom", "extra special per atom"};

Bed read_lammps_data(std::string_view text, const std::string& file) {
  Bed bed;
  bed.source = file;
  bed.format = BedFormat::lammps_data;
  const std::vector<Line> lines = split_lines(text);
  std::optional<std::uint64_t> n_atoms;
  std::size_t k = 1;  // line 1 is the title
  for (; k < lines.size(); ++k) {
    const auto [body, comment] = split_comment(lines[k].text);
    if (body.empty()) continue;
    if (kDataSections.count(body)) break;
    const auto t = tokens(body);
    std::string keyword;  // the words after the leading numbers: "atoms", "atom types", "xlo xhi", ...
    std::size_t first_word = 0;
    while (first_word < t.size() && !std::isalpha(static_cast<unsigned char>(t[first_word].front()))) ++first_word;
    for (std::size_t i = std::max<std::size_t>(1, first_word); i < t.size(); ++i) {
      if (i > std::max<std::size_t>(1, first_word)) keyword += ' ';
      keyword.append(t[i]);  // (append, not `" " + std::string`: g++ 12 flags that with a false -Wrestrict at -O2)
    }
    if (keyword == "atoms") {
      std::uint64_t n;
      if (!to_u64(t[0], n)) bad(file, lines[k].number, "atom count " + quoted(t[0]) + " is not a non-negative integer");
      n_atoms = n;
    } else if (keyword == "atom types") {
      std::uint64_t n;
      if (!to_u64(t[0], n) || n == 0) bad(file, lines[k].number, "atom type count " + quoted(t[0]) + " is not a positive integer");
    } else if (keyword == "xlo xhi" || keyword == "ylo yhi" || keyword == "zlo zhi") {
      const double lo = number(file, lines[k], t[0], "box bound"), hi = number(file, lines[k], t[1], "box bound");
      if (!(hi > lo)) bad(file, lines[k].number, "box bounds " + quoted(body) + ": hi must exceed lo");
      if (keyword == "zlo zhi") bed.z_lo_m = lo, bed.z_hi_m = hi;
    } else if (t.size() == 6 && t[3] == "xy" && t[4] == "xz" && t[5] == "yz") {
      bad(file, lines[k].number, "a triclinic box (xy xz yz): the drum's box is orthogonal, periodic along z only; write the data file from an orthogonal box");
    } else if (kZeroHeaderKeywords.count(keyword)) {
      std::uint64_t n;
      if (!to_u64(t[0], n)) bad(file, lines[k].number, "count " + quoted(t[0]) + " is not a non-negative integer");
      if (n > 0) bad(file, lines[k].number, quoted(body) + ": a bed holds spheres only (no bonds, ellipsoids, lines, triangles or bodies)");
    } else {
      bad(file, lines[k].number, "unknown header line " + quoted(body) + " (expected 'N atoms', 'N atom types', 'lo hi xlo xhi' ... or a section such as Atoms); is this a LAMMPS data file?");
    }
  }
  if (!n_atoms) bad(file, 0, "no 'N atoms' line in the header; not a LAMMPS data file (write one with LAMMPS' write_data or `millsound bed`)");
  std::map<std::uint64_t, std::size_t> index_of_id;
  bool atoms_seen = false, velocities_seen = false;
  std::vector<Line> velocity_lines;
  std::size_t velocities_header = 0;
  while (k < lines.size()) {
    const auto [body, comment] = split_comment(lines[k].text);
    if (body.empty()) {
      ++k;
      continue;
    }
    if (!kDataSections.count(body))
      bad(file, lines[k].number, "expected a section keyword (Atoms, Velocities, Masses), got " + quoted(lines[k].text) +
                                     "; the line count of the section before it may not match its header");
    const std::string section(body);
    const std::string hint(comment);
    const std::size_t header_line = lines[k].number;
    std::vector<Line> data;
    for (++k; k < lines.size(); ++k) {
      const auto [b, c] = split_comment(lines[k].text);
      if (b.empty()) continue;
      if (std::isalpha(static_cast<unsigned char>(b.front()))) break;
      data.push_back({lines[k].number, b});
    }
    if (section == "Masses") continue;  // mass comes from diameter and density (atom_style sphere)
    if (section == "Atoms") {
      if (atoms_seen) bad(file, header_line, "a second Atoms section; a data file has one");
      atoms_seen = true;
      if (!hint.empty() && hint != "sphere" && hint != "granular")
        bad(file, header_line, "Atoms section of atom_style " + hint + "; millsound reads atom_style sphere (LAMMPS) or granular (LIGGGHTS): id type diameter density x y z [ix iy iz]. Write the data file with atom_style sphere");
      if (data.size() != *n_atoms)
        bad(file, header_line, "the header says " + std::to_string(*n_atoms) + " atoms but the Atoms section has " +
                                   std::to_string(data.size()) + " lines; the file is truncated or its header is wrong");
      for (const Line& l : data) {
        const auto t = tokens(l.text);
        if (t.size() != 7 && t.size() != 10)
          bad(file, l.number, "an Atoms line with " + std::to_string(t.size()) + " columns (" + quoted(l.text) +
                                  "); expected atom_style sphere/granular: id type diameter density x y z [ix iy iz]");
        BedBall b;
        b.line = l.number;
        b.id = atom_id(file, l, t[0]);
        std::int64_t type;
        if (!to_i64(t[1], type) || type < 1) bad(file, l.number, "atom type " + quoted(t[1]) + " is not a positive integer");
        const double diameter = number(file, l, t[2], "diameter");
        if (!(diameter > 0.0)) bad(file, l.number, "diameter " + quoted(t[2]) + " must be > 0 (a point particle is no ball)");
        b.radius_m = 0.5 * diameter;
        b.density_kg_m3 = number(file, l, t[3], "density");
        b.position_m = {number(file, l, t[4], "x"), number(file, l, t[5], "y"), number(file, l, t[6], "z")};
        for (std::size_t c = 7; c < t.size(); ++c) {  // image flags: the position is x itself (LAMMPS), flags only count crossings
          std::int64_t image;
          if (!to_i64(t[c], image)) bad(file, l.number, "image flag " + quoted(t[c]) + " is not an integer");
        }
        bed.balls.push_back(b);
      }
    } else if (section == "Velocities") {
      if (velocities_seen) bad(file, header_line, "a second Velocities section; a data file has one");
      velocities_seen = true;
      velocities_header = header_line;
      velocity_lines = std::move(data);
    } else {
      bad(file, header_line, "section " + section + ": a bed holds spheres only (sections Atoms, Velocities, Masses)");
    }
  }
  if (!atoms_seen) bad(file, 0, "no Atoms section; the file has a header but no balls");
  sort_by_id(bed);
  for (std::size_t i = 0; i < bed.balls.size(); ++i) index_of_id[bed.balls[i].id] = i;
  if (velocities_seen) {
    if (velocity_lines.size() != bed.balls.size())
      bad(file, velocities_header, "the Velocities section has " + std::to_string(velocity_lines.size()) + " lines for " +
                                       std::to_string(bed.balls.size()) + " atoms; give every atom one line (or none)");
    std::vector<char> seen(bed.balls.size(), 0);
    for (const Line& l : velocity_lines) {
      const auto t = tokens(l.text);
      if (t.size() != 7)
        bad(file, l.number, "a Velocities line with " + std::to_string(t.size()) + " columns (" + quoted(l.text) +
                                "); expected atom_style sphere/granular: id vx vy vz wx wy wz");
      const std::uint64_t id = atom_id(file, l, t[0]);
      const auto it = index_of_id.find(id);
      if (it == index_of_id.end()) bad(file, l.number, "velocity of atom id " + std::to_string(id) + ", which the Atoms section does not have");
      if (seen[it->second]++) bad(file, l.number, "a second velocity of atom id " + std::to_string(id));
      BedBall& b = bed.balls[it->second];
      b.velocity_m_s = {number(file, l, t[1], "vx"), number(file, l, t[2], "vy"), number(file, l, t[3], "vz")};
      b.angular_velocity_rad_s = {number(file, l, t[4], "wx"), number(file, l, t[5], "wy"), number(file, l, t[6], "wz")};
    }
    bed.has_velocities = bed.has_angular_velocities = true;
  }
  return bed;
}

// ---- LAMMPS / LIGGGHTS text dump (dump custom / atom): the last frame ------------------------------------

Bed read_lammps_dump(std::string_view text, const std::string& file) {
  Bed bed;
  bed.source = file;
  bed.format = BedFormat::lammps_dump;
  const std::vector<Line> lines = split_lines(text);
  std::size_t k = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (trim(lines[i].text) == "ITEM: TIMESTEP") k = i;
  if (k == lines.size()) bad(file, 1, "no 'ITEM: TIMESTEP' line: not a LAMMPS text dump");
  std::optional<std::uint64_t> n_atoms;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool box = false;
  for (++k; k < lines.size(); ++k) {
    const std::string_view l = trim(lines[k].text);
    if (l.rfind("ITEM:", 0) != 0) continue;  // the value lines of items we skip
    if (l == "ITEM: NUMBER OF ATOMS") {
      std::uint64_t n;
      if (k + 1 >= lines.size() || !to_u64(trim(lines[k + 1].text), n))
        bad(file, lines[k].number + 1, "expected the atom count after ITEM: NUMBER OF ATOMS");
      n_atoms = n;
    } else if (l.rfind("ITEM: BOX BOUNDS", 0) == 0) {
      if (l.find("xy") != std::string_view::npos)
        bad(file, lines[k].number, "a triclinic box (xy xz yz): the drum's box is orthogonal, periodic along z only");
      if (k + 3 >= lines.size()) bad(file, lines[k].number, "ITEM: BOX BOUNDS needs three lines 'lo hi'");
      for (int a = 0; a < 3; ++a) {
        const Line& bl = lines[k + 1 + static_cast<std::size_t>(a)];
        const auto t = tokens(bl.text);
        if (t.size() < 2) bad(file, bl.number, "expected 'lo hi' of the box, got " + quoted(bl.text));
        lo[a] = number(file, bl, t[0], "box bound");
        hi[a] = number(file, bl, t[1], "box bound");
      }
      box = true;
      bed.z_lo_m = lo[2], bed.z_hi_m = hi[2];
    } else if (l.rfind("ITEM: ATOMS", 0) == 0) {
      if (!n_atoms) bad(file, lines[k].number, "ITEM: ATOMS before ITEM: NUMBER OF ATOMS");
      const auto cols = tokens(l.substr(std::string_view("ITEM: ATOMS").size()));
      auto col = [&](std::initializer_list<const char*> names) -> int {
        for (const char* n : names)
          for (std::size_t c = 0; c < cols.size(); ++c)
            if (cols[c] == n) return static_cast<int>(c);
        return -1;
      };
      const int id = col({"id"});
      if (id < 0) bad(file, lines[k].number, "missing column id in " + quoted(l) + "; dump with 'dump ... custom N file id x y z ...'");
      // positions: x (wrapped), xu (unwrapped), xs / xsu (scaled by the box)
      int pos[3];
      bool scaled = false;
      const char* axes[3][4] = {{"x", "xu", "xs", "xsu"}, {"y", "yu", "ys", "ysu"}, {"z", "zu", "zs", "zsu"}};
      for (int a = 0; a < 3; ++a) {
        pos[a] = col({axes[a][0], axes[a][1]});
        if (pos[a] < 0) {
          pos[a] = col({axes[a][2], axes[a][3]});
          if (pos[a] >= 0) scaled = true;
        }
        if (pos[a] < 0) bad(file, lines[k].number, std::string("missing column ") + axes[a][0] + " in " + quoted(l) + "; the dump needs id x y z");
      }
      if (scaled && !box) bad(file, lines[k].number, "scaled coordinates without ITEM: BOX BOUNDS");
      auto triple = [&](const char* a, const char* b, const char* c, int out[3]) {
        out[0] = col({a}), out[1] = col({b}), out[2] = col({c});
        const int given = (out[0] >= 0) + (out[1] >= 0) + (out[2] >= 0);
        if (given > 0 && given < 3)
          bad(file, lines[k].number, std::string("missing column ") + (out[0] < 0 ? a : out[1] < 0 ? b : c) + " in " + quoted(l) +
                                         ": give all of " + a + " " + b + " " + c + " or none");
        return given == 3;
      };
      int vel[3], omega[3];
      bed.has_velocities = triple("vx", "vy", "vz", vel);
      bed.has_angular_velocities = triple("omegax", "omegay", "omegaz", omega) || triple("wx", "wy", "wz", omega);
      const int radius = col({"radius"}), diameter = col({"diameter"});
      std::size_t have = 0;  // non-blank lines after ITEM: ATOMS
      for (std::size_t i = k + 1; i < lines.size(); ++i) have += !trim(lines[i].text).empty();
      if (have != *n_atoms)
        bad(file, lines[k].number, "the last frame has " + std::to_string(have) + " atom lines, ITEM: NUMBER OF ATOMS says " +
                                       std::to_string(*n_atoms) + (have < *n_atoms ? "; the dump is truncated" : "; the frame is damaged"));
      const std::size_t need = cols.size();
      for (std::size_t i = 0; i < *n_atoms; ++i) {
        const Line& al = lines[k + 1 + i];
        const auto t = tokens(al.text);
        if (t.size() != need)
          bad(file, al.number, "an atom line with " + std::to_string(t.size()) + " columns, the ITEM: ATOMS line names " +
                                   std::to_string(need) + " (" + quoted(al.text) + ")");
        BedBall b;
        b.line = al.number;
        b.id = atom_id(file, al, t[static_cast<std::size_t>(id)]);
        double x[3];
        for (int a = 0; a < 3; ++a) {
          x[a] = number(file, al, t[static_cast<std::size_t>(pos[a])], axes[a][0]);
          if (scaled && cols[static_cast<std::size_t>(pos[a])].size() >= 2 && cols[static_cast<std::size_t>(pos[a])][1] == 's')
            x[a] = lo[a] + x[a] * (hi[a] - lo[a]);
        }
        b.position_m = {x[0], x[1], x[2]};
        if (bed.has_velocities)
          b.velocity_m_s = {number(file, al, t[static_cast<std::size_t>(vel[0])], "vx"), number(file, al, t[static_cast<std::size_t>(vel[1])], "vy"),
                            number(file, al, t[static_cast<std::size_t>(vel[2])], "vz")};
        if (bed.has_angular_velocities)
          b.angular_velocity_rad_s = {number(file, al, t[static_cast<std::size_t>(omega[0])], "omegax"),
                                      number(file, al, t[static_cast<std::size_t>(omega[1])], "omegay"),
                                      number(file, al, t[static_cast<std::size_t>(omega[2])], "omegaz")};
        if (radius >= 0) b.radius_m = number(file, al, t[static_cast<std::size_t>(radius)], "radius");
        else if (diameter >= 0) b.radius_m = 0.5 * number(file, al, t[static_cast<std::size_t>(diameter)], "diameter");
        if ((radius >= 0 || diameter >= 0) && !(b.radius_m > 0.0)) bad(file, al.number, "radius must be > 0");
        bed.balls.push_back(b);
      }
      sort_by_id(bed);
      return bed;
    }
  }
  bad(file, lines.back().number, "the last frame has no ITEM: ATOMS section; the dump is truncated");
}

// ---- millsound VTK snapshot (write_vtp) -----------------------------------------------------------------

Bed read_vtp(std::string_view text, const std::string& file) {
  Bed bed;
  bed.source = file;
  bed.format = BedFormat::vtp;
  auto line_at = [&](std::size_t offset) { return static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n')) + 1; };
  const std::size_t piece = text.find("NumberOfPoints=\"");
  if (piece == std::string_view::npos) bad(file, 1, "no Piece with NumberOfPoints: not a millsound VTK snapshot (final.vtp, snapshots/step_*.vtp)");
  std::uint64_t n = 0;
  {
    const std::size_t b = piece + 16, e = text.find('"', b);
    if (e == std::string_view::npos || !to_u64(text.substr(b, e - b), n)) bad(file, line_at(piece), "NumberOfPoints is not a count");
  }
  // every DataArray: its Name (the Points array has none) and its numbers
  std::map<std::string, std::pair<std::size_t, std::vector<double>>> arrays;
  std::size_t at = 0;
  while ((at = text.find("<DataArray", at)) != std::string_view::npos) {
    const std::size_t close = text.find('>', at);
    const std::size_t end = text.find("</DataArray>", close);
    if (close == std::string_view::npos || end == std::string_view::npos) bad(file, line_at(at), "unterminated DataArray; the file is truncated");
    const std::string_view tag = text.substr(at, close - at);
    std::string name = "Points";
    const std::size_t nm = tag.find("Name=\"");
    if (nm != std::string_view::npos) name = std::string(tag.substr(nm + 6, tag.find('"', nm + 6) - nm - 6));
    std::vector<double> values;
    if (name == "Points" || name == "id" || name == "radius" || name == "velocity" || name == "angular_velocity") {
      std::size_t first = close + 1;
      while (first < end && std::isspace(static_cast<unsigned char>(text[first]))) ++first;
      const std::size_t data_line = line_at(first);
      for (std::string_view t : tokens(text.substr(close + 1, end - close - 1))) {
        double v;
        if (!to_double(t, v)) bad(file, data_line, "DataArray " + name + ": " + quoted(t) + " is not a finite number");
        values.push_back(v);
      }
      arrays[name] = {data_line, std::move(values)};
    }
    at = end;
  }
  auto get = [&](const std::string& name, std::size_t components, bool required) -> const std::vector<double>* {
    const auto it = arrays.find(name);
    if (it == arrays.end()) {
      if (required) bad(file, line_at(piece), "no DataArray " + name + "; not a millsound VTK snapshot");
      return nullptr;
    }
    if (it->second.second.size() != n * components)
      bad(file, it->second.first, "DataArray " + name + " holds " + std::to_string(it->second.second.size()) + " numbers, " +
                                      std::to_string(n) + " points need " + std::to_string(n * components) + "; the file is damaged");
    return &it->second.second;
  };
  const auto* points = get("Points", 3, true);
  const auto* ids = get("id", 1, false);
  const auto* radius = get("radius", 1, false);
  const auto* velocity = get("velocity", 3, false);
  const auto* omega = get("angular_velocity", 3, false);
  const std::size_t points_line = arrays["Points"].first;
  bed.has_velocities = velocity != nullptr;
  bed.has_angular_velocities = omega != nullptr;
  for (std::size_t i = 0; i < n; ++i) {
    BedBall b;
    b.line = points_line + i;
    const double id = ids ? (*ids)[i] : static_cast<double>(i);
    if (!(id >= 0.0) || id != std::floor(id)) bad(file, arrays["id"].first + i, "id " + std::to_string(id) + " is not a non-negative integer");
    b.id = static_cast<std::uint64_t>(id) + 1;  // millsound ids count from 0, atom-IDs from 1
    b.position_m = {(*points)[3 * i], (*points)[3 * i + 1], (*points)[3 * i + 2]};
    if (radius) b.radius_m = (*radius)[i];
    if (velocity) b.velocity_m_s = {(*velocity)[3 * i], (*velocity)[3 * i + 1], (*velocity)[3 * i + 2]};
    if (omega) b.angular_velocity_rad_s = {(*omega)[3 * i], (*omega)[3 * i + 1], (*omega)[3 * i + 2]};
    bed.balls.push_back(b);
  }
  sort_by_id(bed);
  return bed;
}

// ---- native millsound bed (.msbed) ----------------------------------------------------------------------

Bed read_native(std::string_view text, const std::string& file) {
  Bed bed;
  bed.source = file;
  bed.format = BedFormat::native;
  const std::size_t json_end = text.find('\n', kNativeMagic.size());
  if (json_end == std::string_view::npos) bad(file, 2, "truncated millsound bed: no header line; write it again");
  nlohmann::json h;
  NativeBedInfo info;
  std::uint64_t bytes = 0;
  std::string hash;
  try {
    h = nlohmann::json::parse(text.substr(kNativeMagic.size(), json_end - kNativeMagic.size()));
    info.particles = h.at("particles"), info.step = h.at("step");
    info.dt_s = h.at("dt_s"), info.skin_m = h.at("skin_m"), info.particle_radius_m = h.at("particle_radius_m");
    info.drum_diameter_m = h.at("drum_diameter_m"), info.drum_length_m = h.at("drum_length_m");
    info.lifter_count = h.at("lifter_count"), info.lifter_height_m = h.at("lifter_height_m"), info.lifter_width_m = h.at("lifter_width_m");
    info.polydisperse = h.at("polydisperse");
    info.variant = h.at("variant");
    bed.time_s = h.at("time_s");
    bytes = h.at("engine_bytes");
    hash = h.at("fnv1a64");
  } catch (const nlohmann::json::exception& e) {
    bad(file, 2, std::string("damaged millsound bed header (") + e.what() + "); write the bed again");
  }
  const std::string_view blob = text.substr(json_end + 1);
  if (blob.size() != bytes)
    bad(file, 3, "truncated or damaged millsound bed: " + std::to_string(blob.size()) + " bytes of engine state, the header says " +
                     std::to_string(bytes) + "; write the bed again");
  if (fnv1a64_hex(blob) != hash) bad(file, 3, "damaged millsound bed: its checksum differs from the header's; write the bed again");
  bed.engine_state = std::string(blob);
  bed.native = info;
  bed.has_velocities = bed.has_angular_velocities = true;
  return bed;
}

}  // namespace

Bed read_bed(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    bad(name, 0, "is a directory, not a bed file; give a LAMMPS/LIGGGHTS data file or dump, a .vtp snapshot or a .msbed bed");
  std::ifstream in(file, std::ios::binary);
  if (!in) bad(name, 0, "cannot open the bed file (drum.initial_state); check the path — a relative path in a scene file is relative to that file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.rfind(kNativeMagic, 0) == 0) return read_native(text, name);
  const std::string_view head = trim(std::string_view(text).substr(0, 512));
  if (head.empty()) bad(name, 1, "empty file: no bed");
  if (head.rfind("<?xml", 0) == 0 || head.find("<VTKFile") != std::string_view::npos) return read_vtp(text, name);
  if (head.rfind("ITEM:", 0) == 0) return read_lammps_dump(text, name);
  return read_lammps_data(text, name);
}

Bed bed_from_engine(const kernels::Engine& engine, bool with_engine_state) {
  Bed bed;
  bed.format = with_engine_state ? BedFormat::native : BedFormat::lammps_data;
  const kernels::ParticleView p = engine.particles();
  bed.balls.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto k = static_cast<kernels::ParticleIndex>(i);
    BedBall& b = bed.balls[i];
    b.id = static_cast<std::uint64_t>(p.id[i]) + 1;
    b.position_m = p.position(k);
    b.velocity_m_s = p.velocity(k);
    b.angular_velocity_rad_s = p.angular_velocity(k);
    b.radius_m = p.radius(k);
  }
  std::sort(bed.balls.begin(), bed.balls.end(), [](const BedBall& a, const BedBall& b) { return a.id < b.id; });
  bed.has_velocities = bed.has_angular_velocities = true;
  bed.time_s = engine.time_s();
  if (with_engine_state) {
    std::ostringstream os(std::ios::binary);
    engine.save(os);
    bed.engine_state = os.str();
    NativeBedInfo info;
    const kernels::EngineConfig& c = engine.config();
    info.particles = p.size();
    info.step = engine.step_count();
    info.dt_s = engine.dt_s();
    info.skin_m = c.skin_m;
    info.particle_radius_m = c.particle_radius_m;
    info.polydisperse = c.polydisperse;
    if (c.cylinder) {
      info.drum_diameter_m = 2.0 * c.cylinder->radius_m;
      info.lifter_count = c.cylinder->lifters.count;
      info.lifter_height_m = c.cylinder->lifters.height_m;
      info.lifter_width_m = c.cylinder->lifters.width_m;
    }
    info.drum_length_m = c.domain.hi.z - c.domain.lo.z;
    info.variant = engine.variant_name();
    bed.native = info;
  }
  return bed;
}

void write_lammps_data(const std::filesystem::path& file, const Bed& bed, const Scene& scene, const std::string& title) {
  const kernels::DomainBox box = engine_config(scene, false).domain;
  std::string one_line = title;
  std::replace(one_line.begin(), one_line.end(), '\n', ' ');
  std::string s;
  s.reserve(bed.balls.size() * 220 + 512);
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "LAMMPS data file written by millsound %s: %s (atom_style sphere; LIGGGHTS granular reads it too)\n\n"
                "%zu atoms\n1 atom types\n\n%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n\nAtoms # sphere\n\n",
                version(), one_line.c_str(), bed.balls.size(), box.lo.x, box.hi.x, box.lo.y, box.hi.y, box.lo.z, box.hi.z);
  s += buf;
  for (const BedBall& b : bed.balls) {
    const double radius = b.radius_m > 0.0 ? b.radius_m : 0.5 * scene.particles.diameter_m;
    std::snprintf(buf, sizeof buf, "%llu 1 %.17g %.17g %.17g %.17g %.17g 0 0 0\n", static_cast<unsigned long long>(b.id),
                  2.0 * radius, scene.particles.material.density_kg_m3, b.position_m.x, b.position_m.y, b.position_m.z);
    s += buf;
  }
  s += "\nVelocities\n\n";
  for (const BedBall& b : bed.balls) {
    std::snprintf(buf, sizeof buf, "%llu %.17g %.17g %.17g %.17g %.17g %.17g\n", static_cast<unsigned long long>(b.id),
                  b.velocity_m_s.x, b.velocity_m_s.y, b.velocity_m_s.z, b.angular_velocity_rad_s.x, b.angular_velocity_rad_s.y,
                  b.angular_velocity_rad_s.z);
    s += buf;
  }
  write_text_file(file, s);
}

void write_native_bed(const std::filesystem::path& file, const Bed& bed, const Scene& scene) {
  if (!bed.native || bed.engine_state.empty())
    throw std::logic_error("write_native_bed: the bed carries no engine state (use bed_from_engine(engine, true))");
  const NativeBedInfo& i = *bed.native;
  nlohmann::json h = {{"format", "millsound-bed"}, {"version", 1}, {"millsound", version()}, {"scene", scene.name},
                      {"particles", i.particles}, {"step", i.step}, {"time_s", bed.time_s}, {"dt_s", i.dt_s},
                      {"skin_m", i.skin_m}, {"particle_radius_m", i.particle_radius_m}, {"polydisperse", i.polydisperse},
                      {"drum_diameter_m", i.drum_diameter_m}, {"drum_length_m", i.drum_length_m},
                      {"lifter_count", i.lifter_count}, {"lifter_height_m", i.lifter_height_m},
                      {"lifter_width_m", i.lifter_width_m}, {"variant", i.variant},
                      {"engine_bytes", bed.engine_state.size()}, {"fnv1a64", fnv1a64_hex(bed.engine_state)}};
  std::string s(kNativeMagic);
  s += h.dump() + "\n";
  s += bed.engine_state;
  write_text_file(file, s);
}

void write_run_beds(const std::filesystem::path& dir, const std::string& stage, const kernels::Engine& engine, const Scene& scene) {
  const BedOutput what = scene.output.beds;
  char title[256];
  std::snprintf(title, sizeof title, "scene %s, %s bed at t = %.9g s", scene.name.c_str(), stage.c_str(), engine.time_s());
  if (what == BedOutput::data || what == BedOutput::both) write_lammps_data(dir / (stage + ".data"), bed_from_engine(engine, false), scene, title);
  if (what == BedOutput::native || what == BedOutput::both) write_native_bed(dir / (stage + ".msbed"), bed_from_engine(engine, true), scene);
}

}  // namespace millsound::drum
