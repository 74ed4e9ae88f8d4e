# SageInstall: `cmake --install` rules and Debian packages (CPack DEB), one per host role.
# Included once at the end of the root CMakeLists.txt (after every target exists).
#
# Components (cmake --install <build> --component C) and their packages:
#   common       sage-common       sage-topic, sage-mission, the DDS profiles, the sysctl file,
#                                  the DDS Security credential script, the documentation; both hosts
#   drone        sage-drone        sage-voxl-bridge, sage-explorer, their systemd units,
#                                  /etc/sage/drone.env and the drone's YAML configurations
#   workstation  sage-workstation  sage-clip-server, sage-clip, its unit, /etc/sage/workstation.env,
#                                  the CLIP model converter (tools/clip)
# sage-drone and sage-workstation depend on sage-common of the same version, so one host may
# carry both. Build the packages with `cpack -G DEB` in the build directory (docs/operations.md).
#
# Layout under the prefix P (CPack: /usr): P/bin, P/share/sage/{dds,tools}, P/share/doc/sage,
# P/lib/systemd/system, P/lib/sysctl.d; environment and YAML files in SAGE_INSTALL_SYSCONFDIR
# (/etc/sage, absolute: use DESTDIR to stage). The units and env files are templates: their
# @SAGE_BINDIR@, @SAGE_DATADIR@, @SAGE_DOCDIR@ and @SAGE_SYSCONFDIR@ are filled in at
# install time from the prefix actually used, so `--prefix /usr/local` works too.
#
# Optional targets (sage-voxl-bridge before it exists, sage-clip-server without LibTorch) are
# skipped with a status message, together with their units: deploy/test_deploy.sh then
# reports what the packages lack.
include_guard(GLOBAL)
include(GNUInstallDirs)

set(SAGE_INSTALL_SYSCONFDIR "/etc/sage" CACHE PATH
    "Environment and YAML configuration files of the SAGE services (relative = under the prefix)")
set(SAGE_DEPLOY_CONFIG_DIR "${SAGE_ROOT_DIR}/deploy/config" CACHE PATH
    "Default YAML configurations installed into SAGE_INSTALL_SYSCONFDIR")
set(SAGE_DEB_MAINTAINER "SAGE developers <sage@localhost>" CACHE STRING
    "Maintainer field of the Debian packages")
option(SAGE_DEB_SHLIBDEPS
    "Compute the packages' library dependencies with dpkg-shlibdeps instead of the lists below" OFF)

set(_sage_datadir "${CMAKE_INSTALL_DATAROOTDIR}/sage")      # share/sage
set(_sage_docdir "${CMAKE_INSTALL_DATAROOTDIR}/doc/sage")   # share/doc/sage
set(_sage_unitdir "lib/systemd/system")                     # systemd's search path under /usr, /usr/local
set(_sage_sysctldir "lib/sysctl.d")                         # systemd-sysctl's, likewise
set(_sage_deploy "${SAGE_ROOT_DIR}/deploy")

# ---------------------------------------------------------------- helpers
# Install a template, its @SAGE_*@ filled in at install time. The prefix is only known then
# (cmake --install --prefix, CPack's /usr), so the code below runs in cmake_install.cmake.
set(_SAGE_TEMPLATE_CODE [=[
set(_sage_p "${CMAKE_INSTALL_PREFIX}")
set(SAGE_BINDIR "${_sage_p}/@BINDIR@")
set(SAGE_DATADIR "${_sage_p}/@DATADIR@")
set(SAGE_DOCDIR "${_sage_p}/@DOCDIR@")
set(SAGE_SYSCONFDIR "@SYSCONFDIR@")
if(NOT IS_ABSOLUTE "${SAGE_SYSCONFDIR}")
  set(SAGE_SYSCONFDIR "${_sage_p}/${SAGE_SYSCONFDIR}")
endif()
set(_sage_dest "@DEST@")
if(NOT IS_ABSOLUTE "${_sage_dest}")
  set(_sage_dest "${_sage_p}/${_sage_dest}")
endif()
configure_file("@SRC@" "@STAGE@/@NAME@" @ONLY)
file(INSTALL DESTINATION "${_sage_dest}" TYPE FILE FILES "@STAGE@/@NAME@")
]=])

# _sage_install_template(SRC DEST COMPONENT): DEST absolute or relative to the prefix.
function(_sage_install_template src dest component)
  get_filename_component(NAME "${src}" NAME)
  set(SRC "${src}")
  set(DEST "${dest}")
  set(STAGE "${CMAKE_BINARY_DIR}/sage-install/${component}")
  set(BINDIR "${CMAKE_INSTALL_BINDIR}")
  set(DATADIR "${_sage_datadir}")
  set(DOCDIR "${_sage_docdir}")
  set(SYSCONFDIR "${SAGE_INSTALL_SYSCONFDIR}")
  string(CONFIGURE "${_SAGE_TEMPLATE_CODE}" code @ONLY)
  install(CODE "${code}" COMPONENT ${component})
endfunction()

# _sage_install_program(TARGET COMPONENT [UNIT file.service]): the binary, and its unit only
# when the binary is there (a unit without its ExecStart would only fail at boot).
function(_sage_install_program target component)
  cmake_parse_arguments(A "" "UNIT" "" ${ARGN})
  if(NOT TARGET ${target})
    set(what "${target}")
    if(A_UNIT)
      string(APPEND what " and ${A_UNIT}")
    endif()
    message(STATUS "SageInstall: no target ${target}: ${what} not installed")
    return()
  endif()
  install(TARGETS ${target} RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}" COMPONENT ${component})
  if(A_UNIT)
    _sage_install_template("${_sage_deploy}/systemd/${A_UNIT}" "${_sage_unitdir}" ${component})
    set_property(GLOBAL APPEND PROPERTY SAGE_INSTALLED_UNITS_${component} ${A_UNIT})
  endif()
endfunction()

# _sage_install_config(SRC NAME COMPONENT): a default YAML into SAGE_INSTALL_SYSCONFDIR/NAME.
function(_sage_install_config src name component)
  if(NOT EXISTS "${src}")
    message(STATUS "SageInstall: ${src} does not exist: ${SAGE_INSTALL_SYSCONFDIR}/${name} "
                   "(referenced by the ${component} environment file) is not installed")
    return()
  endif()
  install(FILES "${src}" DESTINATION "${SAGE_INSTALL_SYSCONFDIR}" RENAME "${name}"
          COMPONENT ${component})
  set_property(GLOBAL APPEND PROPERTY SAGE_CONFFILES_${component} "${name}")
endfunction()

# ---------------------------------------------------------------- common (both hosts)
_sage_install_program(sage-topic common)
_sage_install_program(sage-mission common)
# Every DDS profile (localhost, Wi-Fi drone / workstation, shm, DDS Security's secure.xml).
file(GLOB _sage_dds_profiles CONFIGURE_DEPENDS "${_sage_deploy}/dds/*.xml")
install(FILES ${_sage_dds_profiles} "${_sage_deploy}/dds/README.md"
        DESTINATION "${_sage_datadir}/dds" COMPONENT common)
# DDS Security credentials (docs/security.md); installed, it needs --sage-topic /usr/bin/sage-topic.
if(EXISTS "${_sage_deploy}/security/make-credentials.sh")
  install(PROGRAMS "${_sage_deploy}/security/make-credentials.sh"
          DESTINATION "${_sage_datadir}/security" COMPONENT common)
endif()
install(FILES "${_sage_deploy}/sysctl/60-sage-dds.conf"
        DESTINATION "${_sage_sysctldir}" COMPONENT common)
file(GLOB _sage_docs CONFIGURE_DEPENDS "${SAGE_ROOT_DIR}/docs/*.md")
install(FILES ${_sage_docs} "${SAGE_ROOT_DIR}/README.md"
        DESTINATION "${_sage_docdir}" COMPONENT common)

# ---------------------------------------------------------------- drone (VOXL 2)
_sage_install_program(sage-voxl-bridge drone UNIT sage-voxl-bridge.service)
_sage_install_program(sage-explorer drone UNIT sage-explorer.service)
_sage_install_template("${_sage_deploy}/systemd/drone.env" "${SAGE_INSTALL_SYSCONFDIR}" drone)
set_property(GLOBAL APPEND PROPERTY SAGE_CONFFILES_drone drone.env)
_sage_install_config("${SAGE_DEPLOY_CONFIG_DIR}/voxl-bridge.yaml" voxl-bridge.yaml drone)
_sage_install_config("${SAGE_DEPLOY_CONFIG_DIR}/explorer-drone.yaml" explorer.yaml drone)

# ---------------------------------------------------------------- workstation (CLIP server)
_sage_install_program(sage-clip-server workstation UNIT sage-clip-server.service)
_sage_install_program(sage-clip workstation)
_sage_install_template("${_sage_deploy}/systemd/workstation.env" "${SAGE_INSTALL_SYSCONFDIR}" workstation)
set_property(GLOBAL APPEND PROPERTY SAGE_CONFFILES_workstation workstation.env)
install(PROGRAMS "${SAGE_ROOT_DIR}/tools/clip/convert_openai.py"
        DESTINATION "${_sage_datadir}/tools/clip" COMPONENT workstation)
install(FILES "${SAGE_ROOT_DIR}/tools/clip/sage_clip_model.py"
        DESTINATION "${_sage_datadir}/tools/clip" COMPONENT workstation)

# ---------------------------------------------------------------- Debian packages (CPack)
# Runtime dependencies on Debian 12 (bookworm), from the binaries' NEEDED entries
# (objdump -p) and `dpkg -S` of the libraries they resolve to; deploy/test_deploy.sh checks
# that every NEEDED library of a packaged binary comes from a listed package. Ceres is linked
# statically (libceres.a): its own dependencies (glog, SuiteSparse, LAPACK, ATLAS's f77blas)
# are listed instead of libceres3. The drone's OpenCV is for sage-voxl-bridge (NV12 -> RGB,
# JPEG). LibTorch needs OpenBLAS at run time (without it: the reference BLAS, ~30x slower).
set(_sage_base_depends "libc6, libgcc-s1, libstdc++6, libddsc0debian")
# The operator tools log their errors through the one main scaffold (common::tool_main);
# sage-mission's found-object report reads the map and writes PNG / JPEG (OpenCV, yaml-cpp
# through the mapping library).
set(SAGE_DEB_DEPENDS_COMMON "${_sage_base_depends}, libspdlog1.10, libfmt9, libyaml-cpp0.7, \
libopencv-core406, libopencv-imgproc406, libopencv-imgcodecs406")
set(SAGE_DEB_DEPENDS_DRONE "${_sage_base_depends}, libyaml-cpp0.7, libspdlog1.10, libfmt9, \
libgoogle-glog0v6, libcholmod3, libcxsparse3, liblapack3 | liblapack.so.3, libatlas3-base, \
libopencv-core406, libopencv-imgproc406, libopencv-imgcodecs406")
set(SAGE_DEB_DEPENDS_WORKSTATION "${_sage_base_depends}, libyaml-cpp0.7, libspdlog1.10, \
libfmt9, libtorch1.13, libopenblas0-pthread, libpcre2-8-0, zlib1g, libopencv-core406, \
libopencv-imgproc406, libopencv-imgcodecs406")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME sage)
set(CPACK_PACKAGE_VENDOR "SAGE")
set(CPACK_PACKAGE_VERSION "${CMAKE_PROJECT_VERSION}")
set(CPACK_PACKAGE_CONTACT "${SAGE_DEB_MAINTAINER}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_COMPONENTS_ALL common drone workstation)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # <name>_<version>-<release>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_ENABLE_COMPONENT_DEPENDS ON)  # drone / workstation -> sage-common (= version)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_STRIP_FILES TRUE)  # RelWithDebInfo binaries are ~100 MB with their debug info
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ${SAGE_DEB_SHLIBDEPS})
if(CMAKE_CROSSCOMPILING)  # else CPack asks dpkg for the build host's architecture
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
    set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
  elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
    set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
  else()
    message(WARNING "SageInstall: set CPACK_DEBIAN_PACKAGE_ARCHITECTURE for ${CMAKE_SYSTEM_PROCESSOR}")
  endif()
endif()

# Maintainer scripts and conffiles, generated per package into the build tree.
set(_sage_pfx "${CPACK_PACKAGING_INSTALL_PREFIX}")
set(_sage_etc "${SAGE_INSTALL_SYSCONFDIR}")
if(NOT IS_ABSOLUTE "${_sage_etc}")
  set(_sage_etc "${_sage_pfx}/${_sage_etc}")
endif()
foreach(comp common drone workstation)
  string(TOUPPER ${comp} COMP)
  set(dir "${CMAKE_BINARY_DIR}/sage-deb/${comp}")
  get_property(units GLOBAL PROPERTY SAGE_INSTALLED_UNITS_${comp})
  get_property(conf GLOBAL PROPERTY SAGE_CONFFILES_${comp})
  list(JOIN units " " units_sp)
  set(extra "")
  if(comp STREQUAL "common")
    # Apply the DDS buffer settings now (systemd-sysctl applies them at every boot). In a
    # container the kernel setting may be read-only: warn, never fail the installation.
    set(postinst "f=${_sage_pfx}/${_sage_sysctldir}/60-sage-dds.conf
  if [ -x /lib/systemd/systemd-sysctl ]; then /lib/systemd/systemd-sysctl \"$f\" || r=1
  elif command -v sysctl >/dev/null 2>&1; then sysctl -q -p \"$f\" || r=1
  else r=1; fi
  [ -z \"\${r:-}\" ] || echo \"sage-common: could not apply $f; run: sysctl -p $f\" >&2")
  else()
    # Units are never enabled, started or restarted by the package: a drone must not start
    # flying software, or restart it mid-flight, because a package was installed.
    set(postinst "if [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi
  echo \"sage-${comp}: edit ${_sage_etc}/${comp}.env, then: systemctl enable --now ${units_sp}\"")
    if(units)
      file(WRITE "${dir}/prerm" "#!/bin/sh
# prerm of sage-${comp} (generated by cmake/SageInstall.cmake): stop and disable the units
# when the package is removed (not on upgrade: a running mission keeps its processes).
set -e
if [ \"$1\" = remove ] && [ -d /run/systemd/system ]; then
  systemctl stop ${units_sp} || true
  systemctl disable ${units_sp} || true
fi
exit 0
")
      list(APPEND extra "${dir}/prerm")
    else()
      file(REMOVE "${dir}/prerm")
    endif()
    file(WRITE "${dir}/postrm" "#!/bin/sh
# postrm of sage-${comp} (generated by cmake/SageInstall.cmake)
set -e
if [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi
exit 0
")
    list(APPEND extra "${dir}/postrm")
  endif()
  file(WRITE "${dir}/postinst" "#!/bin/sh
# postinst of sage-${comp} (generated by cmake/SageInstall.cmake)
set -e
if [ \"$1\" = configure ]; then
  ${postinst}
fi
exit 0
")
  list(APPEND extra "${dir}/postinst")
  if(conf)
    list(TRANSFORM conf PREPEND "${_sage_etc}/")
    list(JOIN conf "\n" conf_lines)
    file(WRITE "${dir}/conffiles" "${conf_lines}\n")
    list(APPEND extra "${dir}/conffiles")
  else()
    file(REMOVE "${dir}/conffiles")
  endif()
  set(CPACK_DEBIAN_${COMP}_PACKAGE_NAME "sage-${comp}")
  set(CPACK_DEBIAN_${COMP}_PACKAGE_CONTROL_EXTRA "${extra}")
  if(NOT SAGE_DEB_SHLIBDEPS)
    set(CPACK_DEBIAN_${COMP}_PACKAGE_DEPENDS "${SAGE_DEB_DEPENDS_${COMP}}")
  endif()
endforeach()
set(CPACK_DEBIAN_COMMON_PACKAGE_RECOMMENDS "openssl")  # make-credentials.sh
set(CPACK_DEBIAN_WORKSTATION_PACKAGE_RECOMMENDS "python3, python3-torch")  # tools/clip converter
# Debian descriptions: a synopsis line, then the long text (CPACK_PACKAGE_DESCRIPTION_SUMMARY
# stays unset: CPack would put it in front of every package's synopsis).
set(CPACK_DEBIAN_COMMON_DESCRIPTION "SAGE common files: operator tools, DDS profiles, docs
SAGE (Semantic-Aware Guided Exploration), language-conditioned drone exploration:
sage-mission and sage-topic, the Cyclone DDS profiles of the drone-workstation Wi-Fi link,
the kernel settings they need, the DDS Security credential script and the documentation.")
set(CPACK_DEBIAN_DRONE_DESCRIPTION "SAGE on the drone: VOXL 2 bridge and explorer
sage-voxl-bridge (ModalAI VOXL 2 MPA pipes <-> DDS, commands to voxl-vision-hub, safety
rules) and sage-explorer (mapping, exploration planning, trajectories), with their systemd
units and configuration in /etc/sage.")
set(CPACK_DEBIAN_WORKSTATION_DESCRIPTION "SAGE on the workstation: CLIP server
sage-clip-server (CLIP patch and query embeddings with LibTorch) with its systemd unit and
configuration in /etc/sage, sage-clip, and the CLIP model converter.")

include(CPack)
cpack_add_component(common DISPLAY_NAME "SAGE common")
cpack_add_component(drone DISPLAY_NAME "SAGE drone" DEPENDS common)
cpack_add_component(workstation DISPLAY_NAME "SAGE workstation" DEPENDS common)
