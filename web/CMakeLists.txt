# The browser front ends (web/README.md): TypeScript bundled by esbuild from
# the npm packages that scripts/install-deps installs with `npm ci`, then
# embedded in the program (src/web) so every page works offline.
set(IMULAB_WEB_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "web/ sources")
find_program(IMULAB_ESBUILD esbuild PATHS ${IMULAB_WEB_DIR}/node_modules/.bin NO_DEFAULT_PATH)
find_program(IMULAB_NODE node)
if(NOT IMULAB_ESBUILD OR NOT IMULAB_NODE)
  message(FATAL_ERROR "web: node or web/node_modules/.bin/esbuild not found; run ./scripts/install-deps (it installs Node.js and runs `npm ci` in web/)")
endif()
set(IMULAB_WEB_OUT ${CMAKE_CURRENT_BINARY_DIR}/dist)

# imulab_web_bundle(NAME [DIR D]) bundles web/src/D/NAME.ts (D defaults to
# NAME; and everything it imports, web/src/common included) into
# dist/NAME.js, one minified IIFE.
function(imulab_web_bundle name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "DIR" "")
  if(NOT arg_DIR)
    set(arg_DIR ${name})
  endif()
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${IMULAB_WEB_DIR}/src/${arg_DIR}/*.ts ${IMULAB_WEB_DIR}/src/common/*.ts)
  add_custom_command(
    OUTPUT ${IMULAB_WEB_OUT}/${name}.js
    COMMAND ${IMULAB_ESBUILD} ${IMULAB_WEB_DIR}/src/${arg_DIR}/${name}.ts --bundle --minify --format=iife
            --target=es2020 --log-level=warning --outfile=${IMULAB_WEB_OUT}/${name}.js
    DEPENDS ${sources} ${IMULAB_WEB_DIR}/package-lock.json
    WORKING_DIRECTORY ${IMULAB_WEB_DIR}
    COMMENT "esbuild web/src/${arg_DIR}/${name}.ts -> ${name}.js"
    VERBATIM)
endfunction()

imulab_web_bundle(report)
imulab_web_bundle(serve)
# The workers that render serve's 3D views (web/src/serve/view_worker.ts).
imulab_web_bundle(view_worker DIR serve)

# Every asset the program can serve or inline, as NAME|FILE (the MIME type
# follows from the name's extension: src/web/assets.cpp).
set(IMULAB_WEB_ASSETS
  "report.js|${IMULAB_WEB_OUT}/report.js"
  "serve.js|${IMULAB_WEB_OUT}/serve.js"
  "view_worker.js|${IMULAB_WEB_OUT}/view_worker.js"
  "uPlot.min.css|${IMULAB_WEB_DIR}/node_modules/uplot/dist/uPlot.min.css"
)
file(GLOB static_files CONFIGURE_DEPENDS ${IMULAB_WEB_DIR}/static/*)
foreach(f ${static_files})
  get_filename_component(n ${f} NAME)
  list(APPEND IMULAB_WEB_ASSETS "${n}|${f}")
endforeach()

# The assets go into the binary with the assembler's .incbin: no hex dump
# through CMake, and the object is rebuilt whenever a file changes.
set(incbin "")
set(table "")
set(files "")
set(i 0)
foreach(entry ${IMULAB_WEB_ASSETS})
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 file)
  string(APPEND incbin "    \".balign 16\\n imulab_web_asset_${i}_begin:\\n .incbin \\\"${file}\\\"\\n imulab_web_asset_${i}_end:\\n .byte 0\\n\"\n")
  string(APPEND table "extern \"C\" const char imulab_web_asset_${i}_begin[];\nextern \"C\" const char imulab_web_asset_${i}_end[];\n")
  string(APPEND rows "    {\"${name}\", {imulab_web_asset_${i}_begin, std::size_t(imulab_web_asset_${i}_end - imulab_web_asset_${i}_begin)}},\n")
  list(APPEND files ${file})
  math(EXPR i "${i} + 1")
endforeach()
set(IMULAB_WEB_INCBIN "${incbin}")
set(IMULAB_WEB_DECLARATIONS "${table}")
set(IMULAB_WEB_ROWS "${rows}")
configure_file(${IMULAB_WEB_DIR}/embedded_assets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cpp @ONLY)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cpp PROPERTIES OBJECT_DEPENDS "${files}")

add_library(imulab_web_assets STATIC ${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cpp ${PROJECT_SOURCE_DIR}/src/web/assets.cpp)
target_include_directories(imulab_web_assets PUBLIC ${PROJECT_SOURCE_DIR}/src)
# Bundled JS is generated in this directory, so the dependency is by file.
add_custom_target(imulab_web_bundles DEPENDS ${IMULAB_WEB_OUT}/report.js ${IMULAB_WEB_OUT}/serve.js ${IMULAB_WEB_OUT}/view_worker.js)
add_dependencies(imulab_web_assets imulab_web_bundles)

# For the browser tests (tests/web): where playwright-core lives.
set(IMULAB_WEB_NODE_MODULES ${IMULAB_WEB_DIR}/node_modules CACHE INTERNAL "playwright-core and friends")
