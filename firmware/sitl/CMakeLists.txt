# SITL: physics, sensors, upload protocol and the MAVLink main around the unchanged
# flight core (fc_core). MAVLink code is generated here, into the build tree, from
# firmware/mavlink/gcs.xml by pymavlink's mavgen (wire protocol 2.0); nothing generated
# is committed. The generator also checks that every payload is <= 255 bytes.
# (GCS_PYTHON: set by firmware/CMakeLists.txt)

# build/firmware/mavlink: c/ (headers), python/gcs_mavlink.py, xml/
set(GCS_MAVLINK_OUT ${CMAKE_BINARY_DIR}/mavlink)
set(GCS_MAVLINK_XML ${CMAKE_CURRENT_SOURCE_DIR}/../mavlink/gcs.xml)
set(GCS_MAVLINK_GEN ${CMAKE_CURRENT_SOURCE_DIR}/../mavlink/generate.py)
add_custom_command(
  OUTPUT ${GCS_MAVLINK_OUT}/stamp ${GCS_MAVLINK_OUT}/c/gcs/mavlink.h
         ${GCS_MAVLINK_OUT}/python/gcs_mavlink.py
  COMMAND ${GCS_PYTHON} ${GCS_MAVLINK_GEN} --out ${GCS_MAVLINK_OUT}
  DEPENDS ${GCS_MAVLINK_XML} ${GCS_MAVLINK_GEN}
  COMMENT "mavgen: gcs dialect (C headers, reduced Python module)"
  VERBATIM)
add_custom_target(gcs_mavlink ALL DEPENDS ${GCS_MAVLINK_OUT}/stamp)

add_library(sitl_lib STATIC sitl_physics.c sitl_sensors.c sitl_upload.c sitl_frames.c sitl_crtp.c sitl_udp.c
            sitl_battery.c sitl_link.c sitl_options.c sitl_telemetry.c sitl_input.c sitl_commands.c sitl_feed.c)
add_dependencies(sitl_lib gcs_mavlink)
target_include_directories(sitl_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# generated headers as system headers: their warnings are not ours
target_include_directories(sitl_lib SYSTEM PUBLIC ${GCS_MAVLINK_OUT}/c)
target_link_libraries(sitl_lib PUBLIC fc_core m)
target_compile_options(sitl_lib PRIVATE ${FC_WARNINGS})

add_executable(sitl sitl_main.c)
target_link_libraries(sitl PRIVATE sitl_lib)
target_compile_options(sitl PRIVATE ${FC_WARNINGS})
if(NOT CMAKE_BUILD_TYPE)
  target_compile_options(sitl PRIVATE -O2)
  target_compile_options(sitl_lib PRIVATE -O2)
endif()

add_executable(sitl_physics_check sitl_physics_check.c)
target_link_libraries(sitl_physics_check PRIVATE sitl_lib)
target_compile_options(sitl_physics_check PRIVATE ${FC_WARNINGS})

file(GLOB SITL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.c)
foreach(test_source ${SITL_TESTS})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE sitl_lib)
  target_include_directories(${test_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../tests)
  target_compile_options(${test_name} PRIVATE -Wall -Wextra -Werror)
  add_test(NAME ${test_name} COMMAND ${test_name} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../..)
endforeach()

# The SITL tests once more with AddressSanitizer and UBSan over the SITL's and the
# core's sources (the upload staging, the acceptance check, command parameters).
if(FC_HAVE_SANITIZERS)
  foreach(test_source ${SITL_TESTS})
    get_filename_component(test_name ${test_source} NAME_WE)
    add_executable(${test_name}_asan ${test_source} sitl_physics.c sitl_sensors.c sitl_upload.c
                   sitl_frames.c sitl_battery.c ${FC_CORE_SOURCES})
    add_dependencies(${test_name}_asan gcs_mavlink fc_shared)
    target_include_directories(${test_name}_asan PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                               ${CMAKE_CURRENT_SOURCE_DIR}/../include ${CMAKE_CURRENT_SOURCE_DIR}/../tests)
    target_include_directories(${test_name}_asan SYSTEM PRIVATE ${GCS_MAVLINK_OUT}/c)
    target_compile_options(${test_name}_asan PRIVATE -fsanitize=address,undefined
                           -fno-sanitize-recover=all -fno-math-errno -g -O1)
    target_link_options(${test_name}_asan PRIVATE -fsanitize=address,undefined)
    target_link_libraries(${test_name}_asan PRIVATE m)
    add_test(NAME ${test_name}_asan COMMAND ${test_name}_asan
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/../..)
  endforeach()
  # The whole SITL with the sanitizers, for the Python tests that feed it out-of-range
  # command parameters over MAVLink (tests/sitl/test_commands.py): UB aborts it.
  get_target_property(SITL_LIB_SOURCES sitl_lib SOURCES)
  add_executable(sitl_asan sitl_main.c ${SITL_LIB_SOURCES} ${FC_CORE_SOURCES})
  add_dependencies(sitl_asan gcs_mavlink fc_shared)
  target_include_directories(sitl_asan PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../include)
  target_include_directories(sitl_asan SYSTEM PRIVATE ${GCS_MAVLINK_OUT}/c)
  target_compile_options(sitl_asan PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all
                         -fno-math-errno -g -O1)
  target_link_options(sitl_asan PRIVATE -fsanitize=address,undefined)
  target_link_libraries(sitl_asan PRIVATE m)
endif()
