#include <gtest/gtest.h>
#include <functional>

#include <limits>

#include "hopnav/core/error.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/core/matrix_types.hpp"
#include "hopnav/core/version.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::core;

using test::problem_of;

TEST(Hdf5Helpers, MatricesRoundTripRowMajorWhateverTheirStorage) {
  const test::TempDir dir;
  Points3 rows(2, 3);
  rows << 1, 2, 3, 4, 5, 6;
  const Eigen::MatrixXd cols = rows;  // column-major copy
  Eigen::VectorXi ints(3);
  ints << 7, -8, 9;
  {
    H5File f(dir / "m.h5", H5File::Mode::create);
    write_matrix(f, "/rows", rows);
    write_matrix(f, "/cols", cols);
    write_matrix(f, "/ints", ints);
  }
  const H5File f(dir / "m.h5", H5File::Mode::read);
  EXPECT_EQ(f.shape("/rows"), (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(f.read_doubles("/rows"), f.read_doubles("/cols"));
  EXPECT_EQ(f.read_doubles("/rows"), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(f.read_int32("/ints"), (std::vector<std::int32_t>{7, -8, 9}));
  EXPECT_EQ(read_matrix(f, "/cols", 2, 3), cols);
  EXPECT_EQ(read_matrix(f, "/ints", 3, 1).col(0), ints.cast<double>());
  EXPECT_EQ(problem_of([&] { (void)read_matrix(f, "/rows", 3); }), "/rows has the wrong shape");
  EXPECT_EQ(problem_of([&] { (void)read_matrix(f, "/rows", -1, 2); }), "/rows has the wrong shape");
}

TEST(Hdf5Helpers, ReadMatrixRefusesNonFiniteValues) {
  const test::TempDir dir;
  {
    H5File f(dir / "n.h5", H5File::Mode::create);
    const double v[2] = {1.0, std::numeric_limits<double>::quiet_NaN()};
    f.write("/v", v, {2});
  }
  const H5File f(dir / "n.h5", H5File::Mode::read);
  EXPECT_EQ(problem_of([&] { (void)read_matrix(f, "/v"); }), "/v holds non-finite values");
}

TEST(Hdf5Helpers, FormatStampsAreCheckedWithTheirOwnWords) {
  const test::TempDir dir;
  const FileFormat body{"hopnav-body", 1, "body file", " (run hopnav preprocess)"};
  const FileFormat field{"hopnav-cached-field", 2, "cached field", ""};
  {
    H5File f(dir / "s.h5", H5File::Mode::create);
    stamp_format(f, body);
    f.create_group("/g");
    stamp_format(f, FileFormat{"hopnav-cached-field", 3, "cached field", ""}, "/g");
  }
  const H5File f(dir / "s.h5", H5File::Mode::read);
  EXPECT_EQ(f.string_attribute("/", "hopnav_version").value_or(""), std::string(hopnav::kVersion));
  EXPECT_NO_THROW(check_format(f, body));
  EXPECT_EQ(problem_of([&] { check_format(f, FileFormat{"hopnav-body", 2, "body file", ""}); }), "unsupported body-file version 1 (this hopnav reads 2)");
  EXPECT_EQ(problem_of([&] { check_format(f, FileFormat{"hopnav-policy", 1, "policy file", ""}); }), "not a hopnav policy file");
  EXPECT_EQ(problem_of([&] { check_format(f, FileFormat{"x", 1, "body file", " (run hopnav preprocess)"}); }),
            "not a hopnav body file (run hopnav preprocess)");
  EXPECT_EQ(problem_of([&] { check_format(f, field, "/g"); }), "/g: unsupported cached-field version 3 (this hopnav reads 2)");
  EXPECT_EQ(problem_of([&] { check_format(f, FileFormat{"hopnav-body", 2, "body file", " (run hopnav preprocess)"}); }),
            "unsupported body-file version 1 (this hopnav reads 2) (run hopnav preprocess)");
  EXPECT_EQ(problem_of([&] { check_format(f, body, "/g"); }), "/g is not a hopnav body file (run hopnav preprocess)");
}
