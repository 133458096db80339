// SPDX-License-Identifier: Apache-2.0
#include "relia/model/kernels.hpp"

#include "gemm.hpp"

#include <algorithm>
#include <cpuid.h>

namespace relia::model {
namespace {

bool cpu_has_avx2() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }
bool cpu_has_avx512() { return __builtin_cpu_supports("avx512f"); }
bool always() { return true; }

// One row per kernel path, in KernelPath's order: a new path is a new row
// (and its kernel object, src/kernels/gemm.hpp).
struct KernelRow {
    KernelPath path;
    std::string_view name;
    bool (*supported)();
    kernels::GemmFunction gemm;
    kernels::GemmHalfFunction gemm_half;  // null: no half-precision weights (float instead)
    kernels::ToHalfFunction to_half;
};
constexpr std::array<KernelRow, kKernelPaths.size()> kKernelTable = {{
    {KernelPath::Portable, "portable", always, kernels::portable::gemm, nullptr, nullptr},
    {KernelPath::Avx2, "avx2", cpu_has_avx2, kernels::avx2::gemm, kernels::avx2::gemm_half, kernels::avx2::to_half},
    {KernelPath::Avx512, "avx512", cpu_has_avx512, kernels::avx512::gemm, kernels::avx512::gemm_half,
     kernels::avx512::to_half},
}};

const KernelRow& row_of(KernelPath path)
{
    const KernelRow& row = kKernelTable[static_cast<std::size_t>(path)];
    return row.path == path ? row : kKernelTable[0];
}

// F16C (the half-to-float conversion the fp16 kernels use): every AVX2 CPU
// known has it, but it is its own CPUID bit (leaf 1, ECX bit 29).
bool has_f16c()
{
    unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
    return __get_cpuid(1, &eax, &ebx, &ecx, &edx) && (ecx & bit_F16C);
}

int flags_for(Epilogue epilogue)
{
    switch (epilogue) {
        case Epilogue::Relu: return kernels::kRelu;
        case Epilogue::Accumulate: return kernels::kAccumulate;
        case Epilogue::Store: break;
    }
    return kernels::kStore;
}

}  // namespace

std::string_view kernel_path_name(KernelPath path) { return row_of(path).name; }

bool kernel_path_supported(KernelPath path) { return row_of(path).supported(); }

std::vector<KernelPath> supported_kernel_paths()
{
    std::vector<KernelPath> paths;
    for (KernelPath path : kKernelPaths)
        if (kernel_path_supported(path)) paths.push_back(path);
    return paths;
}

KernelPath best_kernel_path() { return supported_kernel_paths().back(); }

std::string_view weight_precision_name(WeightPrecision precision)
{
    return precision == WeightPrecision::Float16 ? "fp16" : "fp32";
}

WeightPrecision KernelChoice::effective_weights() const
{
    static const bool f16c = has_f16c();
    return !row_of(path).gemm_half || !f16c ? WeightPrecision::Float32 : weights;
}

std::string KernelChoice::describe() const
{
    return std::string(kernel_path_name(path)) + ", " + std::string(weight_precision_name(effective_weights())) +
           " weights";
}

PackedLinear::PackedLinear(const float* weights, const float* bias, int outputs, int depth, KernelChoice choice)
    : outputs_(outputs),
      depth_(depth),
      bias_(static_cast<std::size_t>((outputs + kPanelWidth - 1) / kPanelWidth))
{
    static_assert(kPanelWidth == kernels::kPanelWidth);
    std::vector<PanelRow> panels(bias_.size() * depth);
    for (int o = 0; o < outputs; ++o) {
        const int panel = o / kPanelWidth, lane = o % kPanelWidth;
        for (int k = 0; k < depth; ++k)
            panels[static_cast<std::size_t>(panel) * depth + k].values[lane] =
                weights[static_cast<std::size_t>(o) * depth + k];
        bias_[panel].values[lane] = bias[o];
    }
    if (choice.effective_weights() == WeightPrecision::Float32) {
        gemm_ = row_of(choice.path).gemm;
        panels_ = std::move(panels);
        return;
    }
    const KernelRow& kernel = row_of(choice.path);
    gemm_half_ = kernel.gemm_half;
    half_panels_.resize(panels.size());
    for (std::size_t row = 0; row < panels.size(); ++row)
        kernel.to_half(panels[row].values, half_panels_[row].values, kPanelWidth);
}

PackedLinear PackedLinear::for_activations(int outputs, int depth, KernelPath path)
{
    const std::vector<float> zeros(static_cast<std::size_t>(outputs) * depth + outputs, 0.0f);
    return PackedLinear(zeros.data(), zeros.data(), outputs, depth, {path, WeightPrecision::Float32});
}

void PackedLinear::load(const float* source, int stride)
{
    for (int o = 0; o < outputs_; ++o) {
        PanelRow* panel = &panels_[static_cast<std::size_t>(o / kPanelWidth) * depth_];
        const float* row = source + static_cast<std::ptrdiff_t>(o) * stride;
        for (int k = 0; k < depth_; ++k) panel[k].values[o % kPanelWidth] = row[k];
    }
}

void PackedLinear::load_transposed(const float* source, int stride)
{
    for (int k = 0; k < depth_; ++k) {
        const float* row = source + static_cast<std::ptrdiff_t>(k) * stride;
        for (int first = 0; first < outputs_; first += kPanelWidth) {
            const int lanes = std::min(kPanelWidth, outputs_ - first);
            std::copy_n(row + first, lanes, panels_[static_cast<std::size_t>(first / kPanelWidth) * depth_ + k].values);
        }
    }
}

void PackedLinear::apply(const float* in, int rows, int in_stride, float* out, int out_stride, Epilogue epilogue) const
{
    if (gemm_half_)
        gemm_half_(in, rows, in_stride, half_panels_.front().values, bias_.front().values, depth_, outputs_, out,
                   out_stride, flags_for(epilogue));
    else
        gemm_(in, rows, in_stride, panels_.front().values, bias_.front().values, depth_, outputs_, out, out_stride,
              flags_for(epilogue));
}

}  // namespace relia::model
