#pragma once
// SIMD-aligned scratch array from fftw_malloc (private to acoustics/src), so cached FFTW plans can run on it.
#include <cstddef>
#include <new>

#include <fftw3.h>

namespace millsound::acoustics::detail {

template <class T>
class FftBuffer {
 public:
  explicit FftBuffer(std::size_t n) : size_(n), data_(static_cast<T*>(fftw_malloc(sizeof(T) * (n > 0 ? n : 1)))) {
    if (data_ == nullptr) throw std::bad_alloc();
  }
  FftBuffer(const FftBuffer&) = delete;
  FftBuffer& operator=(const FftBuffer&) = delete;
  ~FftBuffer() { fftw_free(data_); }
  T* data() { return data_; }
  T& operator[](std::size_t i) { return data_[i]; }
  std::size_t size() const { return size_; }

 private:
  std::size_t size_;
  T* data_;
};

}  // namespace millsound::acoustics::detail
