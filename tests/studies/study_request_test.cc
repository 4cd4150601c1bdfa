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

}  // namespace
}  // namespace laminate::server
