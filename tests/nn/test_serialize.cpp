#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cosil/core/rng.hpp"
#include "cosil/nn/init.hpp"
#include "cosil/nn/lstm.hpp"
#include "cosil/nn/mlp.hpp"
#include "cosil/nn/serialize.hpp"

using namespace cosil;
using namespace cosil::nn;
namespace fs = std::filesystem;

namespace {
struct Net {
  Mlp<float> head{4, {6}, 2};
  Lstm<float> rnn{3, 5};
  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    head.for_each_parameter(join_name(prefix, "head"), f);
    rnn.for_each_parameter(join_name(prefix, "rnn"), f);
  }
};

fs::path temp_file(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("cosil-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string load_error(const std::vector<unsigned char>& bytes, const ParameterList<float>& list) {
  try {
    decode_parameters(bytes, list, "net.cosil");
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("parameters round-trip through the cosil file format", "[nn][serialize]") {
  Rng rng(1);
  Net a, b;
  auto pa = parameters_of<float>(a), pb = parameters_of<float>(b);
  for (auto& ref : pa) fill_uniform(ref.parameter->value, 1.0, rng);
  const auto path = temp_file("net.cosil");
  save_parameters(path, pa);
  CHECK_FALSE(fs::exists(path.string() + ".tmp" + std::to_string(::getpid())));  // written atomically
  load_parameters(path, pb);
  for (std::size_t k = 0; k < pa.size(); ++k) CHECK(pa[k].parameter->value == pb[k].parameter->value);
  CHECK(pa[0].name == "head.0.weight");
  CHECK(pa.back().name == "rnn.bias_hh_l0");
}

TEST_CASE("corrupt or mismatched parameter files are rejected with a message naming the problem", "[nn][serialize]") {
  Rng rng(2);
  Net net;
  auto list = parameters_of<float>(net);
  for (auto& ref : list) fill_uniform(ref.parameter->value, 1.0, rng);
  const auto good = encode_parameters(list);
  const Matrix<float> before = list[0].parameter->value;

  auto bad = good;
  bad[0] = 'X';
  CHECK_THAT(load_error(bad, list), Catch::Contains("bad magic"));

  bad = good;
  bad[8] = 9;
  CHECK_THAT(load_error(bad, list), Catch::Contains("format version 9"));

  CHECK_THAT(load_error(std::vector<unsigned char>(good.begin(), good.begin() + 100), list), Catch::Contains("truncated"));

  bad = good;
  bad[bad.size() / 2] ^= 0x40;  // a flipped bit in the middle of the data
  CHECK_THAT(load_error(bad, list), Catch::Contains("checksum mismatch"));

  bad = good;
  bad.push_back(0);
  CHECK_THAT(load_error(bad, list), Catch::Contains("unexpected bytes"));

  // wrong scalar type: a double network's file into a float network
  Parameter<double> pd("head.0.weight", 6, 4);
  const auto doubles = encode_parameters(ParameterList<double>{{"head.0.weight", &pd}});
  CHECK_THAT(load_error(doubles, list), Catch::Contains("float64") && Catch::Contains("float32"));

  // wrong shape and wrong name
  Mlp<float> other(4, {7}, 2);
  Lstm<float> rnn(3, 5);
  ParameterList<float> wrong = parameters_of<float>(other, "head");
  for (auto& r : parameters_of<float>(rnn, "rnn")) wrong.push_back(r);
  CHECK_THAT(load_error(encode_parameters(wrong), list), Catch::Contains("'head.0.weight' is 7x4") && Catch::Contains("6x4"));
  auto renamed = list;
  renamed[1].name = "head.0.offset";
  CHECK_THAT(load_error(encode_parameters(renamed), list), Catch::Contains("expects 'head.0.bias'"));

  // nothing was changed by the failed loads
  CHECK(list[0].parameter->value == before);
  CHECK_THROWS_AS(load_parameters(temp_file("missing.cosil"), list), IoError);
}

TEST_CASE("the .npz export is a valid zip of .npy arrays", "[nn][serialize]") {
  Net net;
  auto list = parameters_of<float>(net);
  list[0].parameter->value.setConstant(1.5f);
  const auto path = temp_file("net.npz");
  save_npz(path, list);
  std::ifstream in(path, std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), {});
  REQUIRE(bytes.size() > 100);
  CHECK(bytes[0] == 'P');
  CHECK(bytes[1] == 'K');
  const std::string text(bytes.begin(), bytes.end());
  CHECK(text.find("head.0.weight.npy") != std::string::npos);
  CHECK(text.find("'shape': (6, 4)") != std::string::npos);
  CHECK(text.find("\x93NUMPY") != std::string::npos);
  // end-of-central-directory record with the number of entries
  const std::size_t eocd = bytes.size() - 22;
  CHECK(bytes[eocd] == 0x50);
  CHECK(bytes[eocd + 1] == 0x4b);
  CHECK(bytes[eocd + 10] == list.size());
}

TEST_CASE("initialisers: bounds, orthogonality, determinism", "[nn][init]") {
  Rng rng(3), rng2(3);
  Linear<double> lin(50, 30), lin2(50, 30);
  init_pytorch_default(lin, rng);
  init_pytorch_default(lin2, rng2);
  CHECK(lin.weight().value == lin2.weight().value);  // same seed, same weights
  CHECK(lin.weight().value.cwiseAbs().maxCoeff() <= 1.0 / std::sqrt(50.0));
  CHECK(lin.weight().value.cwiseAbs().maxCoeff() > 0.9 / std::sqrt(50.0));
  init_fan_in(lin, rng);
  CHECK(lin.weight().value.cwiseAbs().maxCoeff() <= 1.0 / std::sqrt(30.0));
  CHECK(lin.bias().value.isConstant(0.1));
  init_uniform(lin, 3e-3, rng);
  CHECK(lin.bias().value.cwiseAbs().maxCoeff() <= 3e-3);
  for (auto [rows, cols] : {std::pair<int, int>{512, 40}, {512, 128}, {40, 100}}) {
    Matrix<double> w(rows, cols);
    init_orthogonal(w, rng);
    const Matrix<double> gram = rows >= cols ? Matrix<double>(w.transpose() * w) : Matrix<double>(w * w.transpose());
    CHECK((gram - Matrix<double>::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff() < 1e-12);
  }
}
