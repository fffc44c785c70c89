# Renderer tests (only when the optional renderer is built): projections, golden image, PNG, video.
if(TARGET mg_render)
  mg_test(test_render SOURCES test_render.c LIBS mg_render
          CASES frame_not_blank box_projection auto_frame_perspective tube_silhouette_shift
                golden_image video_frame_count video_errors png_io text_labels bad_input)
endif()
