// SPDX-License-Identifier: MIT
#include "golden_support.h"

#include <H5Cpp.h>

#include <algorithm>

namespace csipos::io::testing_support {

golden_array read_golden_complex(const std::filesystem::path& file, const std::string& path) {
  H5::H5File f(file.string(), H5F_ACC_RDONLY);
  const auto ds = f.openDataSet(path);
  const auto space = ds.getSpace();
  golden_array a;
  a.dims.resize(static_cast<std::size_t>(space.getSimpleExtentNdims()));
  space.getSimpleExtentDims(reinterpret_cast<hsize_t*>(a.dims.data()));
  std::size_t n = 1;
  for (const auto d : a.dims) n *= d;
  H5::CompType t(sizeof(std::complex<double>));
  t.insertMember("r", 0, H5::PredType::NATIVE_DOUBLE);
  t.insertMember("i", sizeof(double), H5::PredType::NATIVE_DOUBLE);
  a.values.resize(n);
  ds.read(a.values.data(), t);
  return a;
}

std::vector<double> read_golden_real(const std::filesystem::path& file, const std::string& path,
                                     std::vector<unsigned long long>* dims) {
  H5::H5File f(file.string(), H5F_ACC_RDONLY);
  const auto ds = f.openDataSet(path);
  const auto space = ds.getSpace();
  std::vector<unsigned long long> d(static_cast<std::size_t>(space.getSimpleExtentNdims()));
  space.getSimpleExtentDims(reinterpret_cast<hsize_t*>(d.data()));
  std::size_t n = 1;
  for (const auto v : d) n *= v;
  std::vector<double> out(n);
  ds.read(out.data(), H5::PredType::NATIVE_DOUBLE);
  if (dims) *dims = d;
  return out;
}

std::vector<std::string> golden_groups(const std::filesystem::path& file) {
  H5::H5File f(file.string(), H5F_ACC_RDONLY);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < f.getNumObjs(); ++i) names.push_back(f.getObjnameByIdx(i));
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace csipos::io::testing_support
