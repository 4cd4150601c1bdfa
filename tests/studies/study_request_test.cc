// The REST translation of StudyService routes (pure, no server).
#include "gtest/gtest.h"
#include "server/rest/study_request.h"

namespace laminate::server {
namespace {

TEST(StudyRequestTest, RoutesAndMessages) {
  auto submit = ParseStudyRequest("POST", "/v1/studies", "",
                                  R"({"study": {"name": "x", "velocity_sweep": {"velocities_m_s": [100]}}, "request_id": "r1"})");
  ASSERT_TRUE(submit.ok()) << submit.status();
  const auto& s = std::get<v1::SubmitStudyRequest>(submit->message);
  EXPECT_EQ(s.request_id(), "r1");
  EXPECT_EQ(s.study().velocity_sweep().velocities_m_s(0), 100);

  auto get = ParseStudyRequest("GET", "/v1/studies/s-0123", "omit_scene=false", "");
  ASSERT_TRUE(get.ok()) << get.status();
  EXPECT_EQ(std::get<v1::GetStudyRequest>(get->message).id(), "s-0123");
  EXPECT_FALSE(std::get<v1::GetStudyRequest>(get->message).omit_scene());

  auto cancel = ParseStudyRequest("POST", "/v1/studies/s-0123:cancel", "", "");
  ASSERT_TRUE(cancel.ok());
  EXPECT_EQ(std::get<v1::CancelStudyRequest>(cancel->message).id(), "s-0123");

  auto list = ParseStudyRequest("GET", "/v1/studies", "page_size=5&page_token=9", "");
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(std::get<v1::ListStudiesRequest>(list->message).page_size(), 5);
}

TEST(StudyRequestTest, ErrorsNameTheProblem) {
  auto bad_field = ParseStudyRequest("POST", "/v1/studies", "", R"({"study": {"velocity_swep": {}}})");
  EXPECT_EQ(bad_field.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_field.status().message().find("velocity_swep"), std::string::npos) << bad_field.status();
  auto method = ParseStudyRequest("DELETE", "/v1/studies/s-1", "", "");
  ASSERT_TRUE(method.ok());
  EXPECT_EQ(method->allow, "GET");
  EXPECT_EQ(ParseStudyRequest("GET", "/v1/studies/a/b", "", "").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ParseStudyRequest("GET", "/v1/studies", "page_size=-1", "").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseStudyRequest("GET", "/v1/studies/s-1", "bogus=1", "").status().code(),
            absl::StatusCode::kInvalidArgument);
}

// GET /v1/studies/{id}/events: the resume point as for job events, the
// Last-Event-ID header winning over ?after_sequence.
TEST(StudyRequestTest, EventsRouteAndResumePoint) {
  auto plain = ParseStudyRequest("GET", "/v1/studies/s-7/events", "", "");
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_EQ(std::get<v1::WatchStudyRequest>(plain->message).id(), "s-7");
  EXPECT_EQ(std::get<v1::WatchStudyRequest>(plain->message).after_sequence(), 0);
  auto query = ParseStudyRequest("GET", "/v1/studies/s-7/events", "after_sequence=4", "");
  ASSERT_TRUE(query.ok()) << query.status();
  EXPECT_EQ(std::get<v1::WatchStudyRequest>(query->message).after_sequence(), 4);
  auto header = ParseStudyRequest("GET", "/v1/studies/s-7/events", "after_sequence=4", "", " 9 ");
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_EQ(std::get<v1::WatchStudyRequest>(header->message).after_sequence(), 9);

  auto negative = ParseStudyRequest("GET", "/v1/studies/s-7/events", "", "", "-1");
  EXPECT_EQ(negative.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(negative.status().message().find("Last-Event-ID"), std::string::npos) << negative.status();
  auto junk = ParseStudyRequest("GET", "/v1/studies/s-7/events", "after_sequence=x", "");
  EXPECT_EQ(junk.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(junk.status().message().find("after_sequence"), std::string::npos) << junk.status();
  EXPECT_EQ(ParseStudyRequest("GET", "/v1/studies/s-7/events", "bogus=1", "").status().code(),
            absl::StatusCode::kInvalidArgument);
  auto post = ParseStudyRequest("POST", "/v1/studies/s-7/events", "", "");
  ASSERT_TRUE(post.ok());
  EXPECT_EQ(post->allow, "GET");
  EXPECT_EQ(ParseStudyRequest("GET", "/v1/studies/bad id/events", "", "").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace laminate::server
