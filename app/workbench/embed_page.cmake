# Writes page.html into a C++ source as a raw string (run at build time: the page is part of the program).
file(READ "${IN}" PAGE)
file(WRITE "${OUT}" "// Generated from app/workbench/page.html by embed_page.cmake; do not edit.\nnamespace gs::workbench {\nextern const char* const kPageHtml;\nconst char* const kPageHtml = R\"GSPAGE(${PAGE})GSPAGE\";\n}\n")
