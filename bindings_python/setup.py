"""pip install of the hilorl Python package from the CMake build: the compiled module, libhilorl.so
and every plugin go into the package (hilorl/lib/), where the runtime finds them.

Offline, with Debian's setuptools (build first, or let this run CMake):
    pip install --no-build-isolation --no-index bindings_python/
HILORL_BUILD_DIR names the build tree (default: <repository>/build); without the built module
there, this configures and builds it (Release, two jobs; HILORL_JOBS changes that).
"""
import glob
import os
import re
import shutil
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def version():
    with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
        return re.search(r"project\(hilorl VERSION ([0-9.]+)", f.read()).group(1)


def built(build):
    return glob.glob(os.path.join(build, "python", "hilorl", "_hilorl*.so"))


class BuildWithRuntime(build_py):
    """The Python sources, plus the module, the runtime and the plugins from the CMake build."""

    def run(self):
        super().run()
        build = os.path.abspath(os.environ.get("HILORL_BUILD_DIR", os.path.join(ROOT, "build")))
        if not built(build):
            jobs = os.environ.get("HILORL_JOBS", "2")
            subprocess.check_call(["cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                                   f"-DPython3_EXECUTABLE={sys.executable}"])
            subprocess.check_call(["cmake", "--build", build, "-j", jobs])
        if not built(build):
            sys.exit(f"hilorl: {build} has no Python module after the build (python3-dev and pybind11-dev missing?)")
        dest = os.path.join(self.build_lib, "hilorl")
        shutil.copy2(built(build)[0], dest)
        lib = os.path.join(dest, "lib")
        os.makedirs(os.path.join(lib, "hilorl", "plugins"), exist_ok=True)
        # The module needs libhilorl.so by its soname; copy the file, not the link.
        for so in glob.glob(os.path.join(build, "lib", "libhilorl.so.*")):
            if re.fullmatch(r"libhilorl\.so\.[0-9]+", os.path.basename(so)):
                shutil.copyfile(os.path.realpath(so), os.path.join(lib, os.path.basename(so)))
        for plugin in glob.glob(os.path.join(build, "lib", "hilorl", "plugins", "*.so")):
            shutil.copy2(plugin, os.path.join(lib, "hilorl", "plugins"))


class BinaryDistribution(Distribution):
    def has_ext_modules(self):  # a platform wheel: it holds compiled code
        return True


setup(
    name="hilorl",
    version=version(),
    description="Hierarchical logical reinforcement learning: Gymnasium-style environments, a vectorised pool, "
                "training and Python predicates over the hilorl runtime",
    packages=["hilorl"],
    python_requires=">=3.9",
    install_requires=["numpy"],
    cmdclass={"build_py": BuildWithRuntime},
    distclass=BinaryDistribution,
    zip_safe=False,
)
