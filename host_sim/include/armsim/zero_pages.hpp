/**
 * @file zero_pages.hpp
 * @brief A fixed-size array in an anonymous memory mapping: every element
 *        starts as all-zero bytes and the kernel supplies each page on first
 *        touch, so a search over a huge grid pays only for the pages it sees.
 *
 * Used for per-node search state by the 3-D and the n-D grid searches.
 * T must be trivially copyable (its all-zero bytes are its initial value).
 */
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <new>
#include <type_traits>
#include <vector>

namespace armsim {

template <class T>
class ZeroPages {
    static_assert(std::is_trivially_copyable<T>::value, "ZeroPages holds plain data");

public:
    /** n elements (at least one is mapped).  Throws std::bad_alloc. */
    explicit ZeroPages(size_t n) : bytes_(std::max<size_t>(n, 1) * sizeof(T)) {
        // MAP_NORESERVE: the mapping is mostly never touched; do not count
        // all of it against the commit limit.
        void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
        if (p == MAP_FAILED) throw std::bad_alloc();
        a_ = static_cast<T*>(p);
    }
    ~ZeroPages() { munmap(a_, bytes_); }
    ZeroPages(const ZeroPages&) = delete;
    ZeroPages& operator=(const ZeroPages&) = delete;

    T& operator[](size_t i) { return a_[i]; }
    const T& operator[](size_t i) const { return a_[i]; }

    /** Bytes of the mapping that are resident (pages touched). */
    size_t resident_bytes() const {
        const long ps = sysconf(_SC_PAGESIZE);
        const size_t np = (bytes_ + ps - 1) / ps;
        std::vector<unsigned char> v(np);
        if (mincore(a_, bytes_, v.data()) != 0) return bytes_;
        size_t res = 0;
        for (unsigned char c : v) res += c & 1;
        return res * ps;
    }

private:
    size_t bytes_;
    T* a_ = nullptr;
};

}  // namespace armsim
