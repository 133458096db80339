#include "relia/model/kernels.hpp"

#include "gemm.hpp"

namespace relia::model {
namespace {

static_assert(kernels::kPanelWidth == 16, "PackedLinear::PanelRow holds one panel row");

kernels::GemmFunction gemm_for(KernelPath path)
{
    switch (path) {
        case KernelPath::Avx2: return kernels::avx2::gemm;
        case KernelPath::Avx512: return kernels::avx512::gemm;
        case KernelPath::Portable: break;
    }
    return kernels::portable::gemm;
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

std::string_view kernel_path_name(KernelPath path)
{
    switch (path) {
        case KernelPath::Avx2: return "avx2";
        case KernelPath::Avx512: return "avx512";
        case KernelPath::Portable: break;
    }
    return "portable";
}

bool kernel_path_supported(KernelPath path)
{
    switch (path) {
        case KernelPath::Avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
        case KernelPath::Avx512: return __builtin_cpu_supports("avx512f");
        case KernelPath::Portable: break;
    }
    return true;
}

std::vector<KernelPath> supported_kernel_paths()
{
    std::vector<KernelPath> paths;
    for (KernelPath path : kKernelPaths)
        if (kernel_path_supported(path)) paths.push_back(path);
    return paths;
}

KernelPath best_kernel_path() { return supported_kernel_paths().back(); }

PackedLinear::PackedLinear(const float* weights, const float* bias, int outputs, int depth, KernelPath path)
    : outputs_(outputs),
      depth_(depth),
      path_(path),
      gemm_(gemm_for(path)),
      panels_(static_cast<std::size_t>((outputs + kernels::kPanelWidth - 1) / kernels::kPanelWidth) * depth),
      bias_(static_cast<std::size_t>((outputs + kernels::kPanelWidth - 1) / kernels::kPanelWidth))
{
    for (int o = 0; o < outputs; ++o) {
        const int panel = o / kernels::kPanelWidth, lane = o % kernels::kPanelWidth;
        for (int k = 0; k < depth; ++k)
            panels_[static_cast<std::size_t>(panel) * depth + k].values[lane] =
                weights[static_cast<std::size_t>(o) * depth + k];
        bias_[panel].values[lane] = bias[o];
    }
}

void PackedLinear::apply(const float* in, int rows, int in_stride, float* out, int out_stride, Epilogue epilogue) const
{
    gemm_(in, rows, in_stride, panels_.front().values, bias_.front().values, depth_, outputs_, out, out_stride,
          flags_for(epilogue));
}

}  // namespace relia::model
