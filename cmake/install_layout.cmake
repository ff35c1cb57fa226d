# Runs at `cmake --install` time (daemon/daemon.cmake, install(CODE)): installs what names other
# installed paths, with the paths of the prefix given to this install, not to the configure step.
#   units        /usr/sbin/saccaded -> <sbindir>/saccaded, /etc/saccade/ -> <sysconfdir>/saccade/,
#                /usr/share/doc/saccade -> <docdir>
#   configuration config/sim.yaml as <sysconfdir>/saccade/saccaded.yaml, sim.scene pointing at
#                <datadir>/saccade/scenes/default.yaml (and as <datadir>/saccade/sim.yaml, the
#                default of saccade-bench perf pipeline)
#   sysusers.d, tmpfiles.d, the Modbus TCP drop-in (an example, under <docdir>/examples)
# sysconfdir follows GNUInstallDirs: /etc for the prefixes / and /usr, /etc/opt/X for /opt/X,
# else <prefix>/etc; an absolute CMAKE_INSTALL_SYSCONFDIR at configure time wins.
cmake_minimum_required(VERSION 3.25)

string(REGEX REPLACE "/+$" "" _prefix "${CMAKE_INSTALL_PREFIX}")  # "/" -> ""

function(_saccade_under_prefix out rel)
  if(IS_ABSOLUTE "${rel}")
    set(${out} "${rel}" PARENT_SCOPE)
  else()
    set(${out} "${_prefix}/${rel}" PARENT_SCOPE)
  endif()
endfunction()

_saccade_under_prefix(_sbindir "${SACCADE_SBINDIR}")
_saccade_under_prefix(_bindir "${SACCADE_BINDIR}")
_saccade_under_prefix(_datadir "${SACCADE_DATADIR}")
_saccade_under_prefix(_docdir "${SACCADE_DOCDIR}")

if(IS_ABSOLUTE "${SACCADE_SYSCONFDIR}")
  set(_sysconfdir "${SACCADE_SYSCONFDIR}")
elseif(_prefix STREQUAL "" OR _prefix STREQUAL "/usr")
  set(_sysconfdir "/etc")
elseif(_prefix MATCHES "^/opt/")
  set(_sysconfdir "/etc${_prefix}")
else()
  set(_sysconfdir "${_prefix}/${SACCADE_SYSCONFDIR}")
endif()

# Debian 12's systemd reads units from /lib/systemd/system (and /usr/lib/systemd/system); it keeps
# sysusers.d and tmpfiles.d under /usr/lib.
if(SACCADE_SYSTEMD_UNITDIR)
  set(_unitdir "${SACCADE_SYSTEMD_UNITDIR}")
elseif(_prefix STREQUAL "" OR _prefix STREQUAL "/usr")
  set(_unitdir "/lib/systemd/system")
else()
  set(_unitdir "${_prefix}/lib/systemd/system")
endif()
if(_prefix STREQUAL "")
  set(_libdir "/usr/lib")
else()
  set(_libdir "${_prefix}/lib")
endif()

set(_stage "${SACCADE_BINARY_DIR}/install-layout")
file(REMOVE_RECURSE "${_stage}")
file(MAKE_DIRECTORY "${_stage}")

function(_saccade_substitute in out)
  file(READ "${in}" _text)
  string(REPLACE "/usr/sbin/saccaded" "${_sbindir}/saccaded" _text "${_text}")
  string(REPLACE "/usr/bin/saccade-foxglove" "${_bindir}/saccade-foxglove" _text "${_text}")
  string(REPLACE "/etc/saccade/" "${_sysconfdir}/saccade/" _text "${_text}")
  string(REPLACE "/usr/share/doc/saccade" "${_docdir}" _text "${_text}")
  file(WRITE "${out}" "${_text}")
endfunction()

foreach(unit saccaded.service saccaded.socket saccade-foxglove.service)
  _saccade_substitute("${SACCADE_SOURCE_DIR}/systemd/${unit}" "${_stage}/${unit}")
endforeach()
file(INSTALL DESTINATION "${_unitdir}" TYPE FILE
  FILES "${_stage}/saccaded.service" "${_stage}/saccaded.socket" "${_stage}/saccade-foxglove.service")

file(INSTALL DESTINATION "${_libdir}/sysusers.d" TYPE FILE RENAME saccade.conf
  FILES "${SACCADE_SOURCE_DIR}/systemd/saccade.sysusers")
file(INSTALL DESTINATION "${_libdir}/tmpfiles.d" TYPE FILE RENAME saccade.conf
  FILES "${SACCADE_SOURCE_DIR}/systemd/saccade.tmpfiles")

# The unit's configuration starts as the simulator's, on the installed default scene.
file(READ "${SACCADE_SOURCE_DIR}/config/sim.yaml" _text)
string(REGEX REPLACE "scene: scenes/default.yaml[^\n]*"
  "scene: ${_datadir}/saccade/scenes/default.yaml   # also lobby, office, warehouse.yaml there"
  _text "${_text}")
if(NOT _text MATCHES "scene: ${_datadir}/saccade/scenes/default.yaml")
  message(FATAL_ERROR "config/sim.yaml: no 'scene: scenes/default.yaml' line to point at the installed scenes")
endif()
# The installed daemon gives control to the group its sysusers.d file creates; the source's
# config/sim.yaml names none, as a build machine need not have the group (control.group must exist).
string(REGEX REPLACE "group: \"\"[^\n]*(\n +#[^\n]*)*"
  "group: saccade                      # members (and root) may start, stop, pause, snapshot"
  _text "${_text}")
if(NOT _text MATCHES "\n  group: saccade ")
  message(FATAL_ERROR "config/sim.yaml: no 'group: \"\"' line to name the installed group")
endif()
file(WRITE "${_stage}/saccaded.yaml" "${_text}")
file(INSTALL DESTINATION "${_sysconfdir}/saccade" TYPE FILE FILES "${_stage}/saccaded.yaml")
# The same, untouched by the administrator: saccade-bench's default configuration.
file(INSTALL DESTINATION "${_datadir}/saccade" TYPE FILE RENAME sim.yaml FILES "${_stage}/saccaded.yaml")

# Examples: the hardware template, the one-webcam configuration (docs/webcam.md) and the drop-in
# for a Modbus TCP pan-tilt unit.
_saccade_substitute("${SACCADE_SOURCE_DIR}/systemd/saccaded.service.d-modbus-tcp.conf" "${_stage}/modbus-tcp.conf")
file(INSTALL DESTINATION "${_docdir}/examples" TYPE FILE
  FILES "${_stage}/modbus-tcp.conf" "${SACCADE_SOURCE_DIR}/config/robot.yaml" "${SACCADE_SOURCE_DIR}/config/webcam.yaml")
