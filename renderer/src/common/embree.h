#pragma once
// Embree 3 and Embree 4 behind one interface: where the two APIs agree the
// renderer calls Embree directly; this header covers where they differ.
// SONAR_EMBREE_MAJOR is set by CMake from the Embree package it found.
//
// - The header: embree3/rtcore.h or embree4/rtcore.h.
// - Ray queries: Embree 3 passes an RTCIntersectContext (rtcInitIntersectContext,
//   coherence as a context flag) before the ray; Embree 4 passes optional
//   RTCIntersectArguments (rtcInitIntersectArguments, coherence as a ray query
//   flag) after it. RayQuery holds whichever the version takes.
#if SONAR_EMBREE_MAJOR == 4
#include <embree4/rtcore.h>
#elif SONAR_EMBREE_MAJOR == 3
#include <embree3/rtcore.h>
#else
#error "SONAR_EMBREE_MAJOR must be 3 or 4"
#endif

namespace sonar::embree {

constexpr int kMajorVersion = RTC_VERSION_MAJOR;

// How the rays of one thread are cast: coherent (packets of neighbouring
// rays) or incoherent. One per thread; it is not changed by a cast.
class RayQuery {
 public:
  explicit RayQuery(bool coherent) {
#if RTC_VERSION_MAJOR >= 4
    rtcInitIntersectArguments(&args_);
    if (coherent) args_.flags = RTC_RAY_QUERY_FLAG_COHERENT;
#else
    rtcInitIntersectContext(&ctx_);
    if (coherent) ctx_.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
#endif
  }

  void intersect1(RTCScene scene, RTCRayHit& rayhit) {
#if RTC_VERSION_MAJOR >= 4
    rtcIntersect1(scene, &rayhit, &args_);
#else
    rtcIntersect1(scene, &ctx_, &rayhit);
#endif
  }

  void intersect16(const int* valid, RTCScene scene, RTCRayHit16& rayhit) {
#if RTC_VERSION_MAJOR >= 4
    rtcIntersect16(valid, scene, &rayhit, &args_);
#else
    rtcIntersect16(valid, scene, &ctx_, &rayhit);
#endif
  }

 private:
#if RTC_VERSION_MAJOR >= 4
  RTCIntersectArguments args_;
#else
  RTCIntersectContext ctx_;
#endif
};

}  // namespace sonar::embree
