# quatfeat-bundle-adjust: a thin main over src/bundle_adjustment (needs Ceres).
if(NOT QUATFEAT_BUILD_APPS OR NOT TARGET quatfeat_bundle_adjustment)
  return()
endif()
quatfeat_add_app(quatfeat-bundle-adjust)
