# tools/: programs behind the study scripts (`make paper`).
add_executable(paper-report paper_report.c)
target_link_libraries(paper-report PRIVATE maglev)
