# cmake -DHARNESS=<fuzz_urdf_loader> -DOUT=<file> -P deep_xml.cmake
# The regression input of the URDF loader's stack overflow (TinyXML parses nested elements by
# recursion): 100 000 nested elements, 700 kB, too big to keep in the corpus, so made here. The
# harness must refuse it with a named error, not crash.
string(REPEAT "<a>" 100000 open)
string(REPEAT "</a>" 100000 close)
file(WRITE "${OUT}" "<robot name=\"deep\">${open}${close}</robot>\n")
execute_process(COMMAND "${HARNESS}" "${OUT}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${HARNESS} ${OUT}: exit ${rc}")
endif()
