# quatfeat-observability: a thin main over src/vio (observability of the VIO filters).
if(NOT QUATFEAT_BUILD_APPS OR NOT TARGET quatfeat_vio)
  return()
endif()
quatfeat_add_app(quatfeat-observability)
