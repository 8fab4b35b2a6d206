# quatfeat-vio: a thin main over src/vio (simulator, EKF, evaluation).
if(NOT QUATFEAT_BUILD_APPS OR NOT TARGET quatfeat_vio)
  return()
endif()
quatfeat_add_app(quatfeat-vio)
