// The comparison harness (issue 9): one program, one subcommand per ctest step.
//
//   harness table IMAGE NAME OUTDIR [--dump]   Table 1 rows of one image (CSV, Markdown;
//                                              --dump: every mesh as OUTDIR/NAME.KEY.dsm)
//   harness report OUTDIR IMAGE CSV...         merged table, README table of IMAGE, spider plot
//   harness openmesh DUMP [--expect-manifold]  cross-check with OpenMesh
//   harness cgal DUMP                          cross-check with CGAL
//   harness fem DUMP PREFIX TETGEN [SWITCHES]  FEM-readiness with the tetgen executable
//                                              (tetgen -d, then tetgen -SWITCHES, default pYq1.4A)
//   harness checked-method                     prints the key of the cross-checked method
#include "checks.hpp"
#include "table.hpp"

#include <cstring>
#include <iostream>

namespace {

int usage() {
    std::cerr << "usage: harness table IMAGE NAME OUTDIR [--dump] | report OUTDIR IMAGE CSV... | openmesh DUMP "
                 "[--expect-manifold] | cgal DUMP | fem DUMP PREFIX TETGEN [SWITCHES] | checked-method\n";
    return 2;
}

}  // namespace

int main(int argc, char **argv) {
    if (argc < 2) return usage();
    const std::string command = argv[1];
    std::vector<std::string> args(argv + 2, argv + argc);
    try {
        if (command == "table" && (args.size() == 3 || (args.size() == 4 && args[3] == "--dump"))) {
            return harness::run_table({args[0], args[1], args[2], args.size() == 4});
        }
        if (command == "report" && args.size() >= 3) {
            return harness::run_report(args[0], args[1], std::vector<std::string>(args.begin() + 2, args.end()));
        }
        if (command == "openmesh" && (args.size() == 1 || (args.size() == 2 && args[1] == "--expect-manifold"))) {
            return harness::check_openmesh(args[0], args.size() == 2);
        }
        if (command == "cgal" && args.size() == 1) return harness::check_cgal(args[0]);
        if (command == "fem" && (args.size() == 3 || args.size() == 4)) {
            return harness::check_fem(args[0], args[1], args[2], args.size() == 4 ? args[3] : "pYq1.4A");
        }
        if (command == "checked-method" && args.empty()) {
            std::cout << harness::checked_method_key() << "\n";
            return 0;
        }
    } catch (const std::exception &e) {
        std::cerr << "harness " << command << ": " << e.what() << "\n";
        return 1;
    }
    return usage();
}
