# The embedded front ends (web/, src/web): every asset is in the binary and
# nothing else can be named; the TypeScript type-checks.
imulab_add_test(test_web_assets SOURCES test_web_assets.cpp LIBS imulab_web_assets LABELS unit)
add_test(NAME web.typecheck COMMAND ${IMULAB_NODE} ${IMULAB_WEB_DIR}/node_modules/typescript/bin/tsc -p ${IMULAB_WEB_DIR}/tsconfig.json)
set_tests_properties(web.typecheck PROPERTIES LABELS unit)
target_compile_definitions(test_web_assets PRIVATE IMULAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
