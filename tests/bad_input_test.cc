// What the tools do with bad input, one table for inspect_model,
// optimize_gait and simulate: the exit code, the message's first words (one
// line on stderr, nothing on stdout), and that the outputs the run was given
// keep their old contents and no other file appears (no half-written result,
// no temporary left).  Every row runs in a folder of its own, prepared with
// the files the row needs.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "biped/gait.h"
#include "biped/io.h"
#include "gtest/gtest.h"
#include "test_gait.h"
#include "tool_runner.h"

namespace biped {
namespace {

namespace fs = std::filesystem;
using testing::RunTool;

// Placeholders in a row's arguments:
//   {dir}      the row's folder
//   {gait}     a good gait file in it (gait.csv)
//   {outputs}  the tool's outputs, files that exist before the run
//              (simulate: --out_csv, --summary_json; optimize_gait: --out)
// and the files a row prepares (name -> contents; the contents "<dir>",
// "<fifo>", "<link:name>" make a folder, a FIFO, a symbolic link).
struct BadInputCase {
  const char* tool;
  std::string args;
  int exit_code;
  // The message after "<tool>: ": its first words, where '*' stands for any
  // text ({dir} is replaced as in args).
  std::string message;
  std::map<std::string, std::string> files = {};
  std::string creates = "";  // a file of {dir} a successful row must write
};

void PrintTo(const BadInputCase& c, std::ostream* os) { *os << c.tool << " " << c.args; }

constexpr const char* kOldContents = "old contents\n";

// Whether `text` starts with `pattern`, '*' in it matching any text.
bool StartsLike(const std::string& text, const std::string& pattern) {
  size_t at = 0, begin = 0;
  for (size_t star; begin <= pattern.size(); begin = star + 1) {
    star = pattern.find('*', begin);
    if (star == std::string::npos) star = pattern.size();
    const std::string piece = pattern.substr(begin, star - begin);
    const size_t found = begin == 0 ? (text.rfind(piece, 0) == 0 ? 0 : std::string::npos)
                                    : text.find(piece, at);
    if (found == std::string::npos) return false;
    at = found + piece.size();
  }
  return true;
}

std::string Replace(std::string text, const std::string& what, const std::string& with) {
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + with.size())) {
    text.replace(at, what.size(), with);
  }
  return text;
}

// A good gait file's text with one cell (row j of the node rows, column c)
// or one line changed.
std::string GaitText() { return FormatGait(testing::MakeTestGait()); }

// A gait library in a row's folder (--gait_library={dir}): the test gait
// (vd = 0.5, T = 0.8) as gait.csv and again with vd = 0.6 as gait06.csv.
const char kLibraryHeader[] =
    "vd_mps,T_s,step_length_m,J1,sum_sq_torque_per_step,cot_torque_per_m,cot_mech,file\n";
const char kRow05[] = "0.5,0.8,0.4,0,0,0,0,gait.csv\n";
const char kRow06[] = "0.6,0.8,0.4,0,0,0,0,gait06.csv\n";
std::map<std::string, std::string> LibraryFiles(const std::string& index) {
  std::string gait06 = GaitText();
  const size_t at = gait06.find("# vd=0.5\n");
  gait06.replace(at, 9, "# vd=0.6\n");
  return {{"index.csv", index}, {"gait06.csv", gait06}};
}
std::string GaitWithCell(int row, int column, const std::string& value) {
  std::vector<std::string> lines;
  std::string line, text = GaitText();
  for (size_t begin = 0, end; begin < text.size(); begin = end + 1) {
    end = text.find('\n', begin);
    lines.push_back(text.substr(begin, end - begin));
  }
  int header = 0;
  while (lines[header][0] == '#') ++header;
  std::string& target = lines[header + 1 + row];
  size_t start = 0;
  for (int c = 0; c < column; ++c) start = target.find(',', start) + 1;
  const size_t stop = target.find(',', start);
  target.replace(start, stop - start, value);
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

class BadInputTest : public ::testing::TestWithParam<BadInputCase> {
 protected:
  void SetUp() override {
    static int count = 0;
    dir_ = ::testing::TempDir() + "/bad_input_" + std::to_string(::getpid()) + "_" +
           std::to_string(count++);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Prepare(const BadInputCase& c) {
    Write("gait.csv", GaitText());
    for (const char* output : {"old.csv", "old.json", "old_gait.csv"}) Write(output, kOldContents);
    for (const auto& [name, contents] : c.files) {
      const std::string path = dir_ + "/" + name;
      if (contents == "<dir>") {
        fs::create_directory(path);
      } else if (contents == "<fifo>") {
        ASSERT_EQ(::mkfifo(path.c_str(), 0644), 0);
      } else if (contents.rfind("<link:", 0) == 0) {
        fs::create_symlink(contents.substr(6, contents.size() - 7), path);
      } else {
        Write(name, contents);
      }
    }
  }
  void Write(const std::string& name, const std::string& contents) {
    std::FILE* f = std::fopen((dir_ + "/" + name).c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(contents.data(), 1, contents.size(), f);
    std::fclose(f);
  }
  std::set<std::string> Entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename());
    return names;
  }
  std::string Arguments(const BadInputCase& c) const {
    const std::string outputs = std::string(c.tool) == "simulate"
                                    ? "--out_csv=" + dir_ + "/old.csv --summary_json=" + dir_ +
                                          "/old.json"
                                    : "--out=" + dir_ + "/old_gait.csv";
    return Expand(Replace(c.args, "{outputs}", outputs));
  }
  std::string Expand(const std::string& text) const {
    const std::string with_gait = Replace(text, "{gait}", dir_ + "/gait.csv");
    return Replace(Replace(with_gait, "{dirname}", fs::path(dir_).filename()), "{dir}", dir_);
  }

  std::string dir_;
};

TEST_P(BadInputTest, ExitsWithOneLineNamingItAndLeavesTheOutputsAlone) {
  const BadInputCase& c = GetParam();
  Prepare(c);
  const std::set<std::string> before = Entries();
  // A simulate row runs the PD (fast) unless it names a controller.
  const std::string args = Arguments(c);
  const auto r = RunTool(c.tool, (std::string(c.tool) == "simulate" ? "--controller=pd " : "") +
                                     args);
  EXPECT_EQ(r.exit_code, c.exit_code) << r.err;
  if (c.exit_code == 2) {
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    const std::string expected = std::string(c.tool) + ": " + Expand(c.message);
    EXPECT_TRUE(StartsLike(r.err, expected))
        << "expected '" << expected << "...', got: " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  if (c.exit_code != 0) {
    for (const char* output : {"old.csv", "old.json", "old_gait.csv"}) {
      EXPECT_EQ(testing::ReadFile(dir_ + "/" + output), kOldContents) << output;
    }
    EXPECT_EQ(Entries(), before) << "a file appeared or went";
  }
  if (!c.creates.empty()) {
    EXPECT_TRUE(testing::FileExists(dir_ + "/" + c.creates)) << c.creates;
  }
}

const std::string kExperimentGait =
    "--gait=" + std::string(BIPED_SOURCE_DIR) + "/data/gait_vd0.5_experiment.csv";
const std::string kPaperFlags = "--flagfile=" + std::string(BIPED_SOURCE_DIR) +
                                "/data/paper_gait.flags";
const std::string kLongName(250, 'a');  // fits NAME_MAX (255) with ".csv"

INSTANTIATE_TEST_SUITE_P(
    Tools, BadInputTest,
    ::testing::Values(
        // --- inspect_model: lists, ranges, numbers.
        BadInputCase{"inspect_model", "--q=1,2,3", 2, "--q: expected 5"},
        BadInputCase{"inspect_model", "--q=1,2,3,4,5,6", 2, "--q: expected 5"},
        BadInputCase{"inspect_model", "--q=a,0,0,0,0", 2, "--q: 'a' is not a number"},
        BadInputCase{"inspect_model", "--q=nan,0,0,0,0", 2, "--q: 'nan' is not a finite"},
        BadInputCase{"inspect_model", "--qd=0,0,inf,0,0", 2, "--qd: 'inf' is not a finite"},
        BadInputCase{"inspect_model", "--u=0,,0,0,0", 2, "--u: '' is not a number"},
        BadInputCase{"inspect_model", "--u=0,0,0,0,0,", 2, "--u: trailing comma"},
        BadInputCase{"inspect_model", "--torso_mass_scale=0", 2, "--torso_mass_scale: must be"},
        BadInputCase{"inspect_model", "--torso_mass_scale=-1", 2, "--torso_mass_scale: must be"},
        BadInputCase{"inspect_model", "--torso_mass_scale=nan", 2, "--torso_mass_scale: must"},
        BadInputCase{"inspect_model", "--torso_mass_scale=abc", 2,
                     "--torso_mass_scale: 'abc' is not a number"},
        BadInputCase{"inspect_model", "--fx_hip=inf", 2, "--fx_hip: must be"},
        BadInputCase{"inspect_model", "--no_such_flag=1", 2, "unknown flag --no_such_flag"},
        // issue: a huge rate printed null fields with exit 0.
        BadInputCase{"inspect_model", "--qd=1e200,0,0,0,0", 2, "--qd: 1e+200 is beyond"},

        // --- optimize_gait: Table 2's flags and the solver's.
        BadInputCase{"optimize_gait", "--N=1 {outputs}", 2, "--N: must be in [4, 2000]"},
        BadInputCase{"optimize_gait", "--dynamics_by_chain_rule=maybe {outputs}", 2,
                     "--dynamics_by_chain_rule: 'maybe' is not"},
        BadInputCase{"optimize_gait", "--loose_stages=-1 {outputs}", 2,
                     "--loose_stages: must be in [0, 1000]"},
        BadInputCase{"optimize_gait", "--loose_stages=1001 {outputs}", 2,
                     "--loose_stages: must be in [0, 1000]"},
        BadInputCase{"optimize_gait", "--loose_function_tolerance=1 {outputs}", 2,
                     "--loose_function_tolerance: must be in [1e-12, 1)"},
        BadInputCase{"optimize_gait", "--loose_function_tolerance=nan {outputs}", 2,
                     "--loose_function_tolerance: must be in"},
        BadInputCase{"optimize_gait", "--N=7 {outputs}", 2, "--N: must be even"},
        BadInputCase{"optimize_gait", "--N=2147483646 {outputs}", 2, "--N: must be in"},
        BadInputCase{"optimize_gait", "--N=100000 {outputs}", 2, "--N: must be in"},
        BadInputCase{"optimize_gait", "--N=abc {outputs}", 2, "--N: 'abc' is not a whole number"},
        BadInputCase{"optimize_gait", "--N=2147483648 {outputs}", 2,
                     "--N: '2147483648' is not a whole number (int32)"},
        BadInputCase{"optimize_gait", "--vd=0 {outputs}", 2, "--vd: must be in"},
        BadInputCase{"optimize_gait", "--vd=-1 {outputs}", 2, "--vd: must be in"},
        BadInputCase{"optimize_gait", "--epsilon=1 {outputs}", 2, "--epsilon: must be in"},
        BadInputCase{"optimize_gait", "--epsilon=0 {outputs}", 2, "--epsilon: must be in"},
        BadInputCase{"optimize_gait", "--wu=-1 {outputs}", 2, "--wu: must be"},
        // issue: --wu=0 gave a non-finite residual; below 1e-6 the torques
        // are not unique (the documented range now says so).
        BadInputCase{"optimize_gait", "--wu=0 {outputs}", 2, "--wu: must be a finite number >="},
        BadInputCase{"optimize_gait", "--x_min=0.9,-0.8,-0.8,-0.8,0,-5,-5,-5,-5,-5 {outputs}", 2,
                     "--x_min: q_min(1) = 0.9 is above q_max(1)"},
        BadInputCase{"optimize_gait", "--u_min=0,600,-500,-500,-500 {outputs}", 2,
                     "--u_min: u_min(2) = 600 is above"},
        BadInputCase{"optimize_gait", "--u_max=0,500,500 {outputs}", 2, "--u_max: expected 5"},
        BadInputCase{"optimize_gait", "--qf=0.32,0.25,0.09,-0.32,abc {outputs}", 2,
                     "--qf: 'abc' is not a number"},
        BadInputCase{"optimize_gait", "--qf=1.5,0.25,0.09,-0.32,-0.25 {outputs}", 2, "--qf:"},
        BadInputCase{"optimize_gait", "--T_max_s=0.1 {outputs}", 2, "--T_max_s: must be above"},
        BadInputCase{"optimize_gait", "--linear_solver=magic {outputs}", 2,
                     "--linear_solver: unknown solver"},
        BadInputCase{"optimize_gait", "--landing_height_m=inf {outputs}", 2,
                     "--landing_height_m: must be in [0, 1] m"},
        BadInputCase{"optimize_gait", "--landing_height_m=0.005 {outputs}", 2,
                     "--landing_height_m: is a height on the interpolant"},
        BadInputCase{"optimize_gait",
                     "--clearance_on_interpolant --landing_height_m=0.005 {outputs}", 2,
                     "--landing_slope_mps: must be in (0, 10] m/s"},
        BadInputCase{"optimize_gait", "--touchdown_speed_mps=-1 {outputs}", 2,
                     "--touchdown_speed_mps: must be in [0, 10] m/s"},
        BadInputCase{"optimize_gait", "--coarse_start_N=50 {outputs}", 2,
                     "--coarse_start_N: must be 0 or even, >= 4 and below --N = 50"},
        BadInputCase{"optimize_gait", "--min_normal_force_n=nan {outputs}", 2,
                     "--min_normal_force_n: must be in [0, 1000] N"},
        // --init_gait: the gait file as simulate's --gait reads it.
        BadInputCase{"optimize_gait", "--init_gait=/no/such/gait.csv {outputs}", 2,
                     "--init_gait: /no/such/gait.csv:0: cannot open"},
        BadInputCase{"optimize_gait", "--init_gait={dir} {outputs}", 2,
                     "--init_gait: {dir}:0: is a directory"},
        BadInputCase{"optimize_gait", "--init_gait={dir}/big.csv {outputs}", 2,
                     "--init_gait: {dir}/big.csv:*: column 'u1': 1e+308 is beyond",
                     {{"big.csv", GaitWithCell(1, 16, "1e308")}}},
        BadInputCase{"optimize_gait", "--init_gait={gait} --coarse_start_N=20 {outputs}", 2,
                     "--init_gait: excludes --coarse_start_N"},
        BadInputCase{"optimize_gait", "--init_gait={gait} --init_gait_duration=half {outputs}", 2,
                     "--init_gait_duration: must be 'gait' or 'scaled', got 'half'"},
        // issue: a non-finite perturbation aborted in a Ceres CHECK.
        BadInputCase{"optimize_gait", kPaperFlags + " --perturb_seed=1 --perturb_q_rad=nan {outputs}",
                     2, "--perturb_q_rad: must be in [0, 1] rad"},
        BadInputCase{"optimize_gait", kPaperFlags + " --perturb_seed=1 --perturb_q_rad=inf {outputs}",
                     2, "--perturb_q_rad: must be in"},
        BadInputCase{"optimize_gait",
                     kPaperFlags + " --perturb_seed=1 --perturb_q_rad=-inf {outputs}", 2,
                     "--perturb_q_rad: must be in"},
        BadInputCase{"optimize_gait",
                     kPaperFlags + " --perturb_seed=1 --perturb_q_rad=1e308 {outputs}", 2,
                     "--perturb_q_rad: must be in"},
        BadInputCase{"optimize_gait", kPaperFlags + " --perturb_seed=1 --perturb_u_nm=nan {outputs}",
                     2, "--perturb_u_nm: must be in"},
        BadInputCase{"optimize_gait",
                     kPaperFlags + " --perturb_seed=1 --perturb_t_fraction=nan {outputs}", 2,
                     "--perturb_t_fraction: must be in"},
        // issue: a missing folder failed only after the whole optimization.
        BadInputCase{"optimize_gait", "--out=/nonexistent/g.csv", 2,
                     "--out: cannot write '/nonexistent/g.csv': folder '/nonexistent' does not"},
        BadInputCase{"optimize_gait", "--out={dir}/link.csv", 2,
                     "--out: '{dir}/link.csv' is a symbolic link",
                     {{"link.csv", "<link:old_gait.csv>"}}},
        // A zero speed or friction weight is a valid problem (the issue's
        // documented values that failed); N = 10 keeps it quick.
        BadInputCase{"optimize_gait", "--N=10 --wv=0 --out={dir}/wv0.csv", 0, "", {}, "wv0.csv"},
        BadInputCase{"optimize_gait", "--N=10 --wr=0 --out={dir}/wr0.csv", 0, "", {}, "wr0.csv"},

        // --- simulate: options and their ranges.
        BadInputCase{"simulate", "--gait={gait} {outputs} --controller=foo", 2,
                     "--controller: unknown controller"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --start=walking", 2,
                     "--start: unknown start"},
        // --start=state: --q0 and --qd0, both, only with it, 5 finite numbers
        // within a gait file's bounds.
        BadInputCase{"simulate", "--gait={gait} {outputs} --start=state --qd0=0,0,0,0,0", 2,
                     "--q0: required with --start=state"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --start=state --q0=0,0,0,0,0", 2,
                     "--qd0: required with --start=state"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --q0=0,0,0,0,0", 2,
                     "--q0: only with --start=state"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --start=rest --qd0=0,0,0,0,0", 2,
                     "--qd0: only with --start=state"},
        BadInputCase{"simulate",
                     "--gait={gait} {outputs} --start=state --q0=0,0,0,0 --qd0=0,0,0,0,0", 2,
                     "--q0: "},
        BadInputCase{"simulate",
                     "--gait={gait} {outputs} --start=state --q0=0,0,nan,0,0 --qd0=0,0,0,0,0", 2,
                     "--q0: 'nan' is not a finite number"},
        BadInputCase{"simulate",
                     "--gait={gait} {outputs} --start=state --q0=0,0,0,0,7 --qd0=0,0,0,0,0", 2,
                     "--q0: value 5 (7) must be in"},
        BadInputCase{"simulate",
                     "--gait={gait} {outputs} --start=state --q0=0,0,0,0,0 --qd0=0,2e3,0,0,0", 2,
                     "--qd0: value 2 (2000) must be in"},
        BadInputCase{"simulate",
                     "--gait={gait} {outputs} --start=state --q0=0,0,0,0,0 --qd0=0,0,0,0,x", 2,
                     "--qd0: 'x' is not a number"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --duration_s=0", 2,
                     "--duration_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --duration_s=-1", 2,
                     "--duration_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --duration_s=inf", 2,
                     "--duration_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --duration_s=abc", 2,
                     "--duration_s: 'abc' is not a number"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --duration_s abc", 2,
                     "--duration_s: 'abc' is not a number"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_feedforward=maybe", 2,
                     "--pd_feedforward: 'maybe' is not true or false"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --control_period_s=0", 2,
                     "--control_period_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --integration_step_s=0.002", 2,
                     "--integration_step_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --torso_mass_scale=0", 2,
                     "--torso_mass_scale: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --impulse_ns=nan", 2,
                     "--impulse_ns: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --impulse_time_s=-1", 2,
                     "--impulse_time_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --impulse_duration_s=0", 2,
                     "--impulse_duration_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --friction_mu=0", 2,
                     "--friction_mu: must be > 0"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --contact=glued", 2,
                     "--contact: unknown contact"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_kp=-1", 2, "--pd_kp: must be"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_kd=nan", 2, "--pd_kd: must be"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_rate=fast", 2, "--pd_rate: "},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_ankle_torque_limit_nm=-1", 2,
                     "--pd_ankle_torque_limit_nm: "},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_ankle_torque_limit_nm=nan", 2,
                     "--pd_ankle_torque_limit_nm: "},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_knee_hip_torque_limit_nm=0", 2,
                     "--pd_knee_hip_torque_limit_nm: "},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_reference=phase", 2,
                     "--pd_reference: "},
        BadInputCase{"simulate", "--gait={gait} {outputs} --pd_past_end=wrap", 2,
                     "--pd_past_end: "},
        BadInputCase{"simulate", "--gait={gait} {outputs} --controller=rhc --rhc_horizon_s=0", 2,
                     "--rhc_horizon_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --controller=rhc --rhc_max_iterations=0",
                     2, "--rhc_max_iterations: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --rhc_setting=magic --controller=rhc", 2,
                     "--rhc_setting: unknown setting"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --controller=rhc --rhc_cost_to_go_second_order",
                     2,
                     "--rhc_cost_to_go_second_order: needs --rhc_setting=cost_to_go"},
        BadInputCase{"simulate",
                     "--gait={gait} {outputs} --controller=rhc --rhc_cost_to_go_gait_fixed_point=false",
                     2, "--rhc_cost_to_go_gait_fixed_point: needs --rhc_setting=cost_to_go"},
        // The expansion does not exist for these options (DDP's terms without the
        // gait's equalities: a torque Hessian that is not positive definite).
        BadInputCase{"simulate", kExperimentGait + " {outputs} --controller=rhc --rhc_setting=cost_to_go "
                     "--rhc_cost_to_go_second_order --rhc_cost_to_go_final_posture_fixed=false "
                     "--rhc_cost_to_go_ankle_torque_fixed=false "
                     "--rhc_cost_to_go_active_boxes_held=false", 2,
                     "--rhc_setting: the gait's cost-to-go cannot be computed"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --no_such_flag=1", 2,
                     "unknown flag --no_such_flag"},
        // issue: 1e-12 and 1e-300 overflowed the step count and ran 10 ms steps.
        BadInputCase{"simulate", "--gait={gait} {outputs} --duration_s=0.5 --integration_step_s=1e-12",
                     2, "--integration_step_s: must be in [1e-07, 0.001] s"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --integration_step_s=1e-300", 2,
                     "--integration_step_s: must be in"},
        // issue: unbounded runs.
        BadInputCase{"simulate", "--gait={gait} {outputs} --control_period_s=1e-300", 2,
                     "--control_period_s: must be in"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --duration_s=1e308", 2,
                     "--duration_s: must be in (0, 100000] s"},

        // --- simulate: the gait file.
        BadInputCase{"simulate", "--gait=/no/such/gait.csv {outputs}", 2,
                     "/no/such/gait.csv:0: cannot open"},
        BadInputCase{"simulate", "--gait=/dev/zero {outputs}", 2, "/dev/zero:0: is a device"},
        BadInputCase{"simulate", "--gait={dir} {outputs}", 2, "{dir}:0: is a directory"},
        // issue: a header line that is only '#' or '# ' aborted.
        BadInputCase{"simulate", "--gait={dir}/h.csv {outputs}", 2,
                     "{dir}/h.csv:1: expected '# key=value'", {{"h.csv", "#\n" + GaitText()}}},
        BadInputCase{"simulate", "--gait={dir}/h.csv {outputs}", 2,
                     "{dir}/h.csv:1: expected '# key=value'", {{"h.csv", "# \n"}}},
        // issue: a NUL inside a number truncated it; a column twice let the
        // last win; absurd values were accepted.
        BadInputCase{"simulate", "--gait={dir}/nul.csv {outputs}", 2,
                     "{dir}/nul.csv:*: column 'q3': a NUL byte inside the number",
                     {{"nul.csv", GaitWithCell(2, 3, std::string("0.1\0" "5", 5))}}},
        BadInputCase{"simulate", "--gait={dir}/dup.csv {outputs}", 2,
                     "{dir}/dup.csv:*: column 'q2' appears twice",
                     {{"dup.csv", Replace(GaitText(), "t,q1,", "t,q2,")}}},
        BadInputCase{"simulate", "--gait={dir}/big.csv {outputs}", 2,
                     "{dir}/big.csv:*: column 'u1': 1e+308 is beyond +-100000 N*m",
                     {{"big.csv", GaitWithCell(1, 16, "1e308")}}},
        // A subnormal is a number (the issue: it was "not a finite number").
        BadInputCase{"simulate", "--gait={dir}/sub.csv --duration_s=0.1", 0, "",
                     {{"sub.csv", GaitWithCell(1, 16, "1e-320")}}},
        BadInputCase{"simulate", "--gait={dir}/f.csv {outputs}", 2, "{dir}/f.csv:0: is a FIFO",
                     {{"f.csv", "<fifo>"}}},

        // --- Flagfiles (issue: unknown flags and lines without dashes ran).
        BadInputCase{"simulate", "--gait={gait} {outputs} --flagfile={dir}/f", 2,
                     "{dir}/f:2: unknown flag --controler", {{"f", "# comment\n--controler=pd\n"}}},
        BadInputCase{"simulate", "--gait={gait} {outputs} --flagfile={dir}/f", 2,
                     "{dir}/f:2: expected '--flag=value'", {{"f", "--duration_s=1\nfoo\n--duration_s=2\n"}}},
        BadInputCase{"simulate", "--gait={gait} {outputs} --flagfile={dir}/f", 2,
                     "{dir}/f:1: --duration_s needs a value", {{"f", "--duration_s\n"}}},
        BadInputCase{"simulate", "--gait={gait} {outputs} --flagfile={dir}", 2,
                     "--flagfile: {dir}: is a directory"},
        BadInputCase{"simulate", "--gait={gait} {outputs} --flagfile={dir}/f", 2,
                     "{dir}/f:2: a control character",
                     {{"f", std::string("--duration_s=1\n\x7f" "ELF\x02\x01\0\0", 23)}}},
        BadInputCase{"optimize_gait", "--flagfile={dir}/f {outputs}", 2,
                     "{dir}/f: --flagfile: /no/such.flags: cannot open",
                     {{"f", "--N=10\n--flagfile=/no/such.flags\n"}}},
        BadInputCase{"optimize_gait", "--flagfile={dir}/f {outputs}", 2,
                     "{dir}/f:3: unknown flag --noN", {{"f", "--N=10\n--nofull_report\n--noN\n"}}},

        // --- simulate: the outputs (issue: half a result set, overwrites,
        // links and FIFOs replaced, a long name failing).
        BadInputCase{"simulate", "--gait={gait} --out_csv={dir}/old.csv --summary_json={dir}/d",
                     2, "--summary_json: '{dir}/d' is a directory", {{"d", "<dir>"}}},
        BadInputCase{"simulate", "--gait={gait} --out_csv={dir}/old.csv --summary_json={dir}/old.csv",
                     2, "--summary_json: '{dir}/old.csv' is also the output of --out_csv"},
        BadInputCase{"simulate",
                     "--gait={gait} --out_csv={dir}/old.csv --summary_json={dir}/../" +
                         std::string("{dirname}") + "/old.csv",
                     2, "--summary_json: '*' is also the output of --out_csv"},
        BadInputCase{"simulate", "--gait={gait} --out_csv={dir}/link.csv", 2,
                     "--out_csv: '{dir}/link.csv' is a symbolic link",
                     {{"link.csv", "<link:old.csv>"}}},
        BadInputCase{"simulate", "--gait={gait} --out_csv={dir}/fifo", 2,
                     "--out_csv: '{dir}/fifo' is a FIFO",
                     {{"fifo", "<fifo>"}}},
        // --- simulate: the gait library and the speed command.
        BadInputCase{"simulate", "--gait_library={dir} {outputs}", 2,
                     "--gait_library: only with --speed_command",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate", "--speed_command=0:0.5 {outputs}", 2,
                     "--speed_command: only with --gait_library"},
        BadInputCase{"simulate",
                     "--gait={gait} --gait_library={dir} --speed_command=0:0.5 {outputs}", 2, "--gait: not with --gait_library",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.5,2:0.7 {outputs}", 2,
                     "--speed_command: speed 0.7 at t=2 outside the library's [0.5, 0.6] m/s",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.4 {outputs}", 2,
                     "--speed_command: speed 0.4 at t=0 outside",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=1:0.5 {outputs}", 2,
                     "--speed_command: the first time must be 0",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate",
                     "--gait_library={dir} --speed_command=0:0.5,2:0.55,2:0.6 {outputs}", 2,
                     "--speed_command: times must be strictly increasing",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.5,x {outputs}", 2,
                     "--speed_command: piece 2 ('x') is not t:v",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate", "--gait={gait} --speed_command_switch=immediate {outputs}", 2,
                     "--speed_command_switch: only with --speed_command"},
        BadInputCase{"simulate",
                     "--gait_library={dir} --speed_command=0:0.5 --speed_command_switch=never "
                     "{outputs}",
                     2, "--speed_command_switch: unknown value 'never'",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06)},
        BadInputCase{"simulate", "--gait_library={dir}/none --speed_command=0:0.5 {outputs}", 2,
                     "{dir}/none/index.csv:0: "},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.5 {outputs}", 2,
                     "{dir}/index.csv:3: vd_mps 0.5 not above",
                     LibraryFiles(std::string(kLibraryHeader) + kRow06 + kRow05)},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.5 {outputs}", 2,
                     "{dir}/index.csv:1: expected the header",
                     LibraryFiles(std::string("vd_mps,T_s,file\n") + kRow05)},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.5 {outputs}", 2,
                     "{dir}/index.csv:2: vd_mps 0.6 but {dir}/gait.csv has vd=0.5",
                     LibraryFiles(std::string(kLibraryHeader) +
                                  "0.6,0.8,0.4,0,0,0,0,gait.csv\n")},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.5 {outputs}", 2,
                     "{dir}/missing.csv:0: ",
                     LibraryFiles(std::string(kLibraryHeader) + kRow05 +
                                  "0.7,0.8,0.4,0,0,0,0,missing.csv\n")},
        BadInputCase{"simulate", "--gait_library={dir} --speed_command=0:0.5 {outputs}", 2,
                     "{dir}/bad.csv:",
                     [] {
                       auto files = LibraryFiles(std::string(kLibraryHeader) + kRow05 +
                                                 "0.7,0.8,0.4,0,0,0,0,bad.csv\n");
                       files["bad.csv"] = "# T=0.8\nnot a gait\n";
                       return files;
                     }()},
        BadInputCase{"simulate",
                     "--gait_library={dir} --speed_command=0:0.5,0.05:0.55 --duration_s=0.1 "
                     "--out_csv={dir}/run.csv",
                     0, "", LibraryFiles(std::string(kLibraryHeader) + kRow05 + kRow06),
                     "run.csv"},
        BadInputCase{"simulate", "--gait={gait} --out_csv=/dev/null", 2,
                     "--out_csv: '/dev/null' is a device"},
        BadInputCase{"simulate", "--gait={gait} --out_csv=/no/such/folder/run.csv", 2,
                     "--out_csv: cannot write"},
        BadInputCase{"simulate", "--gait={gait} --duration_s=0.1 --out_csv={dir}/" + kLongName +
                                     ".csv",
                     0, "", {}, kLongName + ".csv"}));

}  // namespace
}  // namespace biped
