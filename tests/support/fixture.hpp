// Reads the text fixtures written by tools/make_*_fixtures.py: "name rows cols" then the values row-major.
#pragma once

#include <catch2/catch.hpp>

#include <Eigen/Core>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

namespace cosil::test {

class Fixture {
 public:
  explicit Fixture(const std::string& name) {
    const std::string path = std::string(COSIL_TEST_DATA_DIR) + "/fixtures/" + name + ".txt";
    std::ifstream in(path);
    if (!in) throw std::runtime_error("missing fixture " + path + " (run tools/make_nn_fixtures.py)");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream head(line);
      std::string key;
      long rows = 0, cols = 0;
      head >> key >> rows >> cols;
      Eigen::MatrixXd m(rows, cols);
      std::getline(in, line);
      std::istringstream values(line);
      for (long i = 0; i < rows; ++i)
        for (long j = 0; j < cols; ++j) values >> m(i, j);
      if (!values) throw std::runtime_error("fixture " + path + ": bad array " + key);
      arrays_[key] = m;
    }
  }
  /// The array as stored (rows × cols).
  const Eigen::MatrixXd& operator[](const std::string& key) const {
    auto it = arrays_.find(key);
    if (it == arrays_.end()) throw std::runtime_error("fixture has no array '" + key + "'");
    return it->second;
  }
  bool has(const std::string& key) const { return arrays_.count(key) != 0; }
  /// The reference for an engine in scalar S: `key_f32` (PyTorch in float32) when S is float and the fixture
  /// has one, else `key` (PyTorch in float64).
  template <class S>
  const Eigen::MatrixXd& reference(const std::string& key) const {
    if (sizeof(S) == 4 && has(key + "_f32")) return (*this)[key + "_f32"];
    return (*this)[key];
  }
  template <class S>
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> get(const std::string& key) const {
    return (*this)[key].cast<S>();
  }
  /// Samples stored one per row, as one column per sample.
  template <class S>
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> columns(const std::string& key) const {
    return (*this)[key].transpose().cast<S>();
  }

 private:
  std::map<std::string, Eigen::MatrixXd> arrays_;
};

/// max |a − b| / max(1, max |b|): the fixtures' error measure.
template <class A, class B>
double max_error(const A& a, const B& b) {
  const Eigen::MatrixXd x = a.template cast<double>(), y = b.template cast<double>();
  REQUIRE(x.rows() == y.rows());
  REQUIRE(x.cols() == y.cols());
  return (x - y).cwiseAbs().maxCoeff() / std::max(1.0, y.cwiseAbs().maxCoeff());
}

/// The tolerance of a fixture comparison: 1e-5 in float, 1e-10 in double (issue #3).
template <class S>
constexpr double fixture_tolerance() {
  return sizeof(S) == 4 ? 1e-5 : 1e-10;
}

}  // namespace cosil::test
